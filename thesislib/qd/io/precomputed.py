"""Precomputed chapter-5 results: run summaries with their provenance, small enough to commit.

A long run (``python -m thesislib chapter5 ... --run``) leaves one checkpoint
folder per run and a ``provenance.json`` that records how the folder was made
(:mod:`thesislib.qd.io.provenance`: every call's command, commit, dates, machine
and wall time). :func:`write` turns such a folder into one JSON file: per run its configuration,
log (coverage, fitness, mixing ratio per iteration), reconstruction errors,
matching factors and final descriptors, plus the provenance. No parameters, no
model weights: a few MB at most. :func:`read` gives the summaries back in the
form :func:`thesislib.qd.io.runs.load_runs` gives them, after checking the
provenance; the book shows such files labelled as precomputed.
"""

from __future__ import annotations

import base64
import datetime as _dt
import json
from pathlib import Path

import numpy as np

from ...files import atomic_write_text
from ..core.accounting import per_loop
from .provenance import FORMAT, PrecomputedError, folder_provenance, load_checked, merged_provenance
from .runs import load_runs, run_name, summary_name

__all__ = ["SUMMARY_FORMAT", "RESOLUTIONS", "write", "read", "missing_runs", "file_studies"]

#: chapter-5 summary files: 2 stores each run's log by column and, where every behaviour value is a
#: float32 (the Box2D tasks' positions), those values as the shortest decimals of their float32s (exact;
#: flagged per run), a quarter smaller than format 1. 3 (issue 41: 15 runs of 10^6 evaluations, whose
#: final archives are most of a file) stores the final elites' ``fitness`` and ``values`` as the
#: base64 of their little-endian bytes (float64; the values as float32 where every one is a float32),
#: named with dtype and shape under ``"encoded"`` per run: the same numbers, exactly, at about half the
#: size of their decimals. :func:`read` reads all three. Any may carry ``"missing"`` (a study made in
#: parts) and ``"studies"`` (some studies of its folder's plan); files since issue 41 say their logs'
#: ``"resolution"`` (``iteration``, or ``loop``: a row per loop)
SUMMARY_FORMAT = 3
_SUMMARY_READS = (FORMAT, 2, SUMMARY_FORMAT)
#: the dtypes format 3 may name for an encoded array (little-endian; nothing else is ever decoded)
_ENCODED_DTYPES = ("<f8", "<f4")


def _float32_exact(values: np.ndarray) -> bool:
    """Whether every value is a float32 (the Box2D tasks' descriptors are; the Walker's means are not)."""
    v = np.asarray(values, dtype=np.float64)
    return bool(np.array_equal(v.astype(np.float32).astype(np.float64), v, equal_nan=True))


def _encode(values, dtype: str) -> tuple[str, list]:
    """``(base64 of the little-endian bytes, [dtype, shape])`` of an array (exact: the bytes themselves)."""
    array = np.ascontiguousarray(np.asarray(values, dtype=np.float64).astype(dtype, copy=False))
    return base64.b64encode(array.tobytes()).decode("ascii"), [dtype, list(array.shape)]


def _decode(text: str, spec) -> np.ndarray:
    """:func:`_encode`'s array back, as float64 (a float32 widened exactly); a dtype other than
    :data:`_ENCODED_DTYPES` or a size that does not fit the shape is a ``ValueError``."""
    dtype, shape = spec
    if dtype not in _ENCODED_DTYPES:
        raise ValueError(f"an encoded array's dtype must be one of {', '.join(_ENCODED_DTYPES)}; got {dtype!r}")
    raw = base64.b64decode(text.encode("ascii"), validate=True)
    count = int(np.prod(shape, dtype=np.int64))
    if len(raw) != count * np.dtype(dtype).itemsize:
        raise ValueError(f"an encoded array of shape {shape} and dtype {dtype} holds {len(raw)} bytes")
    return np.frombuffer(raw, dtype=dtype).astype(np.float64).reshape(shape)


def _jsonable(summary: dict) -> dict:
    """One run's summary as format 3 stores it (see :data:`SUMMARY_FORMAT`)."""
    out, encoded = {}, {}
    where = f"run {summary.get('env')}/{summary.get('method')}/seed-{summary.get('seed')}"
    for k, v in summary.items():
        if k in ("params", "folder", "showcase"):  # no parameters in a committed file
            continue
        if k in ("values", "fitness"):  # the bytes, not their decimals
            out[k], encoded[k] = _encode(v, "<f4" if k == "values" and _float32_exact(v) else "<f8")
        elif k == "log":  # by column: the field names once, not once per iteration
            keys = list(v[0]) if v else []
            if any(list(e) != keys for e in v):
                raise PrecomputedError(f"{where}: its log entries do not all have the fields {keys}")
            out[k] = {"columns": keys, "data": [_operators_column([e[key] for e in v]) if key == "operators"
                                                else [e[key] for e in v] for key in keys]}
        else:
            out[k] = v.tolist() if isinstance(v, np.ndarray) else v
    if encoded:
        out["encoded"] = encoded
    return out


def _operators_column(rows: list) -> list | dict:
    """The log's ``operators`` column (issue 39's counts, ``{kind: [made, new, replaced, failed]}`` per
    row) in a compact form: ``{"kinds": names, "rows": [[kind index, made, new, replaced, failed, ...]]}``
    (a third of the size; :func:`_operators_rows` gives it back exactly). Left as it is if a row has none."""
    if any(r is None for r in rows):
        return rows
    kinds = list(dict.fromkeys(k for r in rows for k in r))
    return {"kinds": kinds, "rows": [[x for k, c in r.items() for x in (kinds.index(k), *c)] for r in rows]}


def _operators_rows(column) -> list:
    """:func:`_operators_column`'s output back as one ``{kind: counts}`` per row."""
    if not isinstance(column, dict):
        return column
    kinds = column["kinds"]
    return [{kinds[int(flat[i])]: [int(x) for x in flat[i + 1: i + 5]] for i in range(0, len(flat), 5)}
            for flat in column["rows"]]


def _expanded(run: dict, fmt: int) -> dict:
    """A run of a summary file back as :func:`~thesislib.qd.io.runs.load_runs` gives it."""
    if fmt >= 2:
        log = run["log"]
        log["data"] = [_operators_rows(c) if name == "operators" else c for name, c in zip(log["columns"], log["data"])]
        if len({len(column) for column in log["data"]}) > 1 or len(log["data"]) != len(log["columns"]):
            raise ValueError(f"its log has columns {log['columns']} of unequal lengths")
        run["log"] = [dict(zip(log["columns"], row)) for row in zip(*log["data"])]
    encoded = run.pop("encoded", {}) if fmt >= 3 else {}
    for key in ("cells", "values", "fitness"):
        run[key] = (_decode(run[key], encoded[key]) if key in encoded else
                    np.asarray(run[key], dtype=np.int64 if key == "cells" else np.float64))
    shape = run.pop("values_float32", None)
    if shape is not None:  # shortest decimals of float32s: back to the same float32s, then the doubles they were
        run["values"] = run["values"].astype(np.float32).astype(np.float64).reshape(shape)
    run["folder"] = None
    return run


#: the resolutions a summary's logs can have (:func:`write`)
RESOLUTIONS = ("iteration", "loop")


def write(runs_folder, out, jobs=None, keep=None, studies=None, resolution: str = "iteration",
          loops: int | None = None, merge: bool = False) -> Path:
    """Summarise every run under ``runs_folder`` with its provenance into the JSON file ``out``.

    ``jobs``: the plan's ``[(RunConfig, loops), ...]`` (the command line rebuilds them from the
    provenance). With them, a study made in parts can be committed before it ends: only the runs that
    finished their loops are written, the others (unfinished or not started) are listed under
    ``"missing"`` by name (:func:`missing_runs`); a run the plan does not hold is an error.
    ``keep``: a part of ``jobs``, the jobs of the plan's ``studies`` (their names, recorded in the file as
    ``"studies"``): only its runs are written and only its runs can be missing (one folder's studies in
    several files, each under the size limit; :func:`file_studies`).
    ``resolution``: ``"iteration"`` (every log row) or ``"loop"`` (a row per loop,
    :func:`~thesislib.qd.core.accounting.per_loop`; runs of 10^6 evaluations in a file under 5 MB),
    recorded in the file as ``"resolution"``.
    ``loops``: the runs that have reached this many loops of their plan's count as finished, recorded
    in the file as ``"loops"`` (a study run at the largest budget that fits, or an interim file of a long
    one: runs stopped by ``chapter5 --run --loops N``, some perhaps further; each run keeps its own
    ``"loops"``, and a reader compares them at the evaluations all of them reached).
    ``merge`` (with ``jobs``): ``out`` may already hold finished runs of the same plan, written from
    another runs folder (a study made in parts on several machines, or whose folder was lost after its
    finished runs were committed): the file's runs and this folder's finished ones are written together,
    in the plan's order, with the calls of both (:func:`_merged`)."""
    if resolution not in RESOLUTIONS:
        raise ValueError(f"resolution must be one of {', '.join(RESOLUTIONS)}; got {resolution!r}")
    if loops is not None and (isinstance(loops, bool) or not isinstance(loops, int) or loops < 1 or jobs is None):
        raise ValueError(f"loops must be a positive integer, with the plan's jobs; got {loops!r}")
    if (keep is None) != (studies is None) or (keep is not None and jobs is None):
        raise ValueError("write: keep (the jobs of some studies of the plan) goes with their names, studies, "
                         "and with the plan's jobs")
    if merge and jobs is None:
        raise ValueError("write: merge adds runs to a file of the same plan, so it needs the plan's jobs")
    runs_folder, out = Path(runs_folder), Path(out)
    provenance = folder_provenance(runs_folder, "chapter5")
    runs = load_runs(runs_folder)
    missing: list[str] = []
    if jobs is not None:
        planned = {run_name(c): n for c, n in jobs}
        stray = sorted(set(summary_name(r) for r in runs) - set(planned))
        if stray:
            raise PrecomputedError(f"{runs_folder} holds runs its provenance's plan does not: {', '.join(stray)}")
        if keep is not None:
            planned = {run_name(c): n for c, n in keep}
            runs = [r for r in runs if summary_name(r) in planned]
        if loops is not None:
            planned = {name: min(n, loops) for name, n in planned.items()}
        runs = [r for r in runs if r["loops"] >= planned[summary_name(r)]]
    entries = [_jsonable(dict(r, log=per_loop(r["log"])) if resolution == "loop" else r) for r in runs]
    settings = {"resolution": resolution, "studies": list(studies) if studies is not None else None,
                "loops": loops}
    if merge and out.exists():
        entries, provenance = _merged(out, entries, provenance, settings)
    if jobs is not None:
        order = list(planned)
        stray = sorted({summary_name(e) for e in entries} - set(order))
        if stray:
            raise PrecomputedError(f"{out} holds runs this folder's plan does not: {', '.join(stray)}")
        entries.sort(key=lambda e: order.index(summary_name(e)))
        held = {summary_name(e) for e in entries}
        missing = [name for name in order if name not in held]
        if not entries:
            raise PrecomputedError(f"{runs_folder}: none of its runs has finished the loops of its plan yet "
                                   f"({len(missing)} to go)")
    data = {"format": SUMMARY_FORMAT, "provenance": provenance,
            "written": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "runs": entries, "resolution": resolution, **({"missing": missing} if missing else {}),
            **({"studies": list(studies)} if studies is not None else {}),
            **({"loops": loops} if loops is not None else {})}
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, json.dumps(data, separators=(",", ":")))
    return out


#: what a run's summary holds that depends on where or when it ran, not on its results
_WHEN = ("timing",)
#: the provenance's record of the plan (``chapter5 --run``'s), which two merged parts must share
_PLAN_KEYS = ("scale", "studies", "budget_factor", "budget_factor_multiplies", "seeds", "engine")


def _results(entry: dict) -> str:
    """A written run without what depends on where or when it ran, as JSON text (a NaN equals a NaN)."""
    return json.dumps({k: v for k, v in entry.items() if k not in _WHEN}, sort_keys=True)


def _merged(out: Path, new: list[dict], provenance: dict, settings: dict) -> tuple[list[dict], dict]:
    """``(runs, provenance)`` of the file ``out`` and a new part (its written runs ``new``, its folder's
    ``provenance``) together: the parts must be of the same plan, written with the same ``settings``
    (resolution, studies, loops) and run under the same numeric settings, and a run in both must hold the
    same results (the file's entry is kept); the calls of both, each once, by their start."""
    data = load_checked(out, _SUMMARY_READS, "chapter5")
    old_prov = data["provenance"]
    theirs = {k: old_prov.get(k) for k in _PLAN_KEYS}
    mine = {k: provenance.get(k) for k in _PLAN_KEYS}
    if theirs != mine:
        raise PrecomputedError(f"{out} holds runs of another plan ({theirs}) than this runs folder ({mine}): a "
                               "study is merged only with its own parts")
    written = {"resolution": data.get("resolution", "iteration"), "studies": data.get("studies"),
               "loops": data.get("loops")}
    if written != settings:
        differs = ", ".join(f"{k} {written[k]!r} there, {settings[k]!r} here" for k in settings
                            if written[k] != settings[k])
        raise PrecomputedError(f"{out} was written otherwise ({differs}): write this part as the file was")
    if data["format"] != SUMMARY_FORMAT:
        raise PrecomputedError(f"{out} is of summary format {data['format']}; runs are merged into a file of "
                               f"format {SUMMARY_FORMAT} (write the first part again)")
    merged = merged_provenance(old_prov, provenance, out, "runs")
    by_name = {summary_name(e): e for e in data["runs"]}
    for e in new:
        name = summary_name(e)
        if name in by_name and _results(by_name[name]) != _results(e):
            raise PrecomputedError(f"run {name} differs between {out} and this runs folder: the same run must "
                                   "give the same results; see `python -m thesislib dispatch --status` on both "
                                   "machines")
        by_name.setdefault(name, e)
    return list(by_name.values()), merged


def file_studies(path) -> list[str] | None:
    """The studies of its folder's plan a file holds (written with ``summarise --study``), ``None`` for all."""
    return load_checked(Path(path), _SUMMARY_READS, "chapter5").get("studies")


def file_loops(path) -> int | None:
    """The loops a file's runs were written at (``summarise --loops``), ``None`` for their plan's."""
    return load_checked(Path(path), _SUMMARY_READS, "chapter5").get("loops")


def missing_runs(path) -> list[str]:
    """The runs a file made in parts does not hold yet (its ``"missing"``; empty for a complete file)."""
    return list(load_checked(Path(path), _SUMMARY_READS, "chapter5").get("missing", []))


def read(path) -> tuple[list[dict], dict]:
    """``(runs, provenance)`` from a file of :func:`write`; each run as :func:`~thesislib.qd.io.runs.load_runs`
    gives it (``cells``, ``values``, ``fitness`` as arrays)."""
    path = Path(path)
    data = load_checked(path, _SUMMARY_READS, "chapter5")
    runs = data.get("runs")
    if not isinstance(runs, list) or not runs:
        raise PrecomputedError(f"{path} holds no runs")
    try:
        runs = [_expanded(r, data["format"]) for r in runs]
    except (KeyError, TypeError, ValueError) as err:
        raise PrecomputedError(f"{path}: a run lacks a field or has one of the wrong kind ({err!r})") from None
    return runs, data["provenance"]
