"""Precomputed chapter-5 results: run summaries with their provenance, small enough to commit.

A long run (``python -m thesislib chapter5 ... --run``) leaves one checkpoint
folder per run and a ``provenance.json`` that records how the folder was made:
the exact command lines, the commit, the dates, the machine and the wall time of
every call (a run resumed over several sessions has several calls). A call is
on record from its start, renewed every minute, so that one killed without
warning still says when it ran (:class:`Call`).
:func:`write` turns such a folder into one JSON file: per run its configuration,
log (coverage, fitness, mixing ratio per iteration), reconstruction errors,
matching factors and final descriptors, plus the provenance. No parameters, no
model weights: a few MB at most. :func:`read` gives the summaries back in the
form :func:`thesislib.qd.io.runs.load_runs` gives them, after checking the
provenance; the book shows such files labelled as precomputed.
"""

from __future__ import annotations

import datetime as _dt
import fcntl
import json
import os
import platform
import re
import shlex
import subprocess
import threading
import time
import uuid
from pathlib import Path

import numpy as np
import torch

from ... import dispatch
from ...interrupts import Interrupted
from ...files import atomic_write_text
from ...paths import REPO_ROOT
from ..core.accounting import per_loop
from .runs import load_runs, run_name, summary_name

__all__ = ["PROVENANCE", "FORMAT", "SUMMARY_FORMAT", "PrecomputedError", "machine", "settings_differ", "commit",
           "Call", "CALL_STATES", "heartbeat_seconds", "record_call", "wall_seconds", "write", "read", "load_checked",
           "missing_runs", "file_studies", "shown_command", "RESOLUTIONS", "check_provenance"]

PROVENANCE = "provenance.json"
#: the format of a ``provenance.json`` (and of the first chapter-5 summary files)
FORMAT = 1
#: chapter-5 summary files: 2 stores each run's log by column and, where every behaviour value is a
#: float32 (the Box2D tasks' positions), those values as the shortest decimals of their float32s (exact;
#: flagged per run), a quarter smaller than format 1; :func:`read` reads both. Either may carry
#: ``"missing"`` (a study made in parts) and ``"studies"`` (some studies of its folder's plan); files
#: since issue 41 say their logs' ``"resolution"`` (``iteration``, or ``loop``: a row per loop)
SUMMARY_FORMAT = 2
_SUMMARY_READS = (FORMAT, SUMMARY_FORMAT)
_CALL_KEYS = {"command": str, "commit": str, "started": str, "finished": str, "wall_seconds": float,
              "machine": dict, "runs_done": int, "runs_failed": int}


class PrecomputedError(ValueError):
    """A precomputed results file or runs folder that is incomplete or lacks its provenance."""


def machine() -> dict:
    """What the runs ran on: host, CPU count, OS and the versions that shape the numbers, and what
    decides the bits (:func:`thesislib.dispatch.provenance`: CPU model and flags, the numeric pins
    and what each library ran, library versions, their fingerprint)."""
    return {"host": platform.node(), "cpus": os.cpu_count(), "platform": platform.platform(),
            "python": platform.python_version(), "numpy": np.__version__, "torch": torch.__version__,
            **dispatch.provenance()}


def settings_differ(provenance: dict) -> str | None:
    """One sentence saying how the numeric settings of a file's calls differ from this process'
    (None when every call ran the pinned settings that hold here, with the same library versions,
    so that rerunning it here gives its numbers)."""
    here_pins, here_problems, here_versions = dispatch.PINS if dispatch.enabled() else {}, dispatch.problems(), \
        dispatch.versions()
    notes = []
    for i, call in enumerate(provenance.get("calls", [])):
        m, name = call.get("machine", {}), f"call {i} ({str(call.get('commit', '?'))[:7]})"
        if "dispatch" not in m:
            notes.append(f"{name} recorded no numeric settings: it ran before the pins of thesislib.dispatch, "
                         "so its numbers follow its CPU's own code paths")
            continue
        why = list(m.get("problems") or [])
        if m["dispatch"].get("pins") != here_pins:
            why.append("other pins")
        why += [f"{k} {m['versions'].get(k)} there, {v} here" for k, v in here_versions.items()
                if m.get("versions", {}).get(k) != v]
        if why:
            notes.append(f"{name} ran other numeric settings ({'; '.join(why)})")
    if here_problems:
        notes.append(f"this process does not run the pinned code ({'; '.join(here_problems)})")
    return None if not notes else "; ".join(notes) + ". Rerunning it here gives other numbers."


def commit(repo: Path | None = None) -> str:
    """The git commit of the code that runs (``"unknown"`` outside a git checkout), ``+dirty`` if modified."""
    repo = REPO_ROOT if repo is None else repo
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True, timeout=10)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=repo,
                               capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    if head.returncode != 0:
        return "unknown"
    return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


#: seconds between two renewals of a running call's record (``THESISLIB_HEARTBEAT`` overrides)
HEARTBEAT_SECONDS = 60.0
#: what a call's ``state`` says: still running, or killed without a word (its record ends at its last
#: heartbeat); ended normally; stopped by a signal it caught (checkpointed); ended by an error
#: (an unreachable scheduler, a crash outside the runs, which count their own failures)
CALL_STATES = ("running", "done", "interrupted", "failed")


def heartbeat_seconds() -> float:
    """The heartbeat interval: ``THESISLIB_HEARTBEAT`` (seconds, a positive number) or :data:`HEARTBEAT_SECONDS`."""
    raw = os.environ.get("THESISLIB_HEARTBEAT")
    if raw is None or raw == "":
        return HEARTBEAT_SECONDS
    try:
        value = float(raw)
    except ValueError:
        value = float("nan")
    if not (value > 0 and np.isfinite(value)):
        raise ValueError(f"THESISLIB_HEARTBEAT must be a positive number of seconds; got {raw!r}")
    return value


class Call:
    """One call of ``chapter5 --run`` or ``chapter4 --run`` (its arguments ``argv``), on record in
    ``folder/provenance.json`` from its start on.

    :meth:`open` (or entering it as a context manager, which closes it by how the block ended) appends
    its record with ``state`` "running"; a daemon thread then renews the record's
    ``finished``, ``wall_seconds`` and run counts every :func:`heartbeat_seconds` (a heartbeat), and
    :meth:`close` writes the last ones with state "done", "interrupted" or "failed". A call that is killed without
    a chance to say so (SIGKILL, a machine taken away) keeps state "running": its record then ends at its
    last heartbeat, at most one interval early, and still counts in :func:`wall_seconds`.
    ``progress()`` gives ``(runs_done, runs_failed)`` so far; ``code_commit``: :func:`commit` when the
    call started (the code its runs import)."""

    def __init__(self, folder, argv: list[str], started: _dt.datetime, progress, extra: dict | None = None,
                 code_commit: str | None = None):
        self.folder, self.argv, self.started, self.progress = Path(folder), list(argv), started, progress
        self.extra, self.code_commit = extra, code_commit if code_commit is not None else commit()
        self.every = heartbeat_seconds()  # checked before the call is on record
        self.id = uuid.uuid4().hex[:16]
        self._machine = machine()
        self._t0 = time.perf_counter()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def open(self) -> "Call":
        self._write("running")
        self._thread = threading.Thread(target=self._beat, args=(self.every,), name="thesislib-heartbeat",
                                        daemon=True)
        self._thread.start()
        return self

    def __enter__(self) -> "Call":
        return self.open()

    def __exit__(self, kind, err, tb) -> bool:
        """Closed by how the block ended: "done", "interrupted" (:class:`~thesislib.interrupts.Interrupted`)
        or "failed" (any other exception, which goes on)."""
        self.close("done" if kind is None else "interrupted" if issubclass(kind, Interrupted) else "failed")
        return False

    def _beat(self, every: float) -> None:
        while not self._stop.wait(every):
            try:
                self._write("running")
            except (OSError, ValueError):  # a full disk, a vanished folder or a damaged file must not stop
                pass  # the runs; the call's end tries again (and says what is wrong)

    def close(self, state: str = "done") -> Path:
        if state not in CALL_STATES[1:]:
            raise ValueError(f"a call closes as one of {CALL_STATES[1:]}; got {state!r}")
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        return self._write(state)

    def _write(self, state: str, wall_seconds: float | None = None) -> Path:
        """Put the call on record as ``state``; ``wall_seconds`` defaults to the time since it was made."""
        done, failed = self.progress()
        if wall_seconds is None:
            wall_seconds = time.perf_counter() - self._t0
        record = {"id": self.id, "state": state, "command": "python -m thesislib " + shlex.join(self.argv),
                  "commit": self.code_commit, "started": self.started.isoformat(timespec="seconds"),
                  "finished": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                  "wall_seconds": round(float(wall_seconds), 1), "machine": self._machine,
                  "runs_done": int(done), "runs_failed": int(failed), **({"plan": self.extra} if self.extra else {})}
        self.folder.mkdir(parents=True, exist_ok=True)
        with open(self.folder / (PROVENANCE + ".lock"), "w") as lock:  # calls into one folder: one at a time
            fcntl.flock(lock, fcntl.LOCK_EX)
            path = self.folder / PROVENANCE
            data = json.loads(path.read_text(encoding="utf-8")) if path.exists() else {"format": FORMAT, "calls": []}
            data.update(self.extra or {})
            mine = [i for i, c in enumerate(data["calls"]) if c.get("id") == self.id]
            if mine:
                data["calls"][mine[0]] = record
            else:
                data["calls"].append(record)
            atomic_write_text(path, json.dumps(data, indent=1))
        return path


def record_call(folder, argv: list[str], started: _dt.datetime, wall_seconds: float, runs_done: int,
                runs_failed: int, extra: dict | None = None, code_commit: str | None = None) -> Path:
    """Append one finished call (state "done") to ``folder/provenance.json`` at once, ``wall_seconds`` as
    given (what :class:`Call` does from a call's start on, for a call already over)."""
    call = Call(folder, argv, started, lambda: (runs_done, runs_failed), extra, code_commit)
    return call._write("done", wall_seconds)


def _float32_exact(values: np.ndarray) -> bool:
    """Whether every value is a float32 (the Box2D tasks' descriptors are; the Walker's means are not)."""
    v = np.asarray(values, dtype=np.float64)
    return bool(np.array_equal(v.astype(np.float32).astype(np.float64), v, equal_nan=True))


def _jsonable(summary: dict) -> dict:
    """One run's summary as format 2 stores it (see :data:`SUMMARY_FORMAT`)."""
    out = {}
    where = f"run {summary.get('env')}/{summary.get('method')}/seed-{summary.get('seed')}"
    for k, v in summary.items():
        if k in ("params", "folder"):
            continue
        if k == "values" and _float32_exact(v):  # the shortest decimals that give back the same float32s
            out[k] = [float(str(x)) for x in np.asarray(v, dtype=np.float32).ravel()]
            out["values_float32"] = list(np.shape(v))  # the shape, and that they are float32s
        elif k == "log":  # by column: the field names once, not once per iteration
            keys = list(v[0]) if v else []
            if any(list(e) != keys for e in v):
                raise PrecomputedError(f"{where}: its log entries do not all have the fields {keys}")
            out[k] = {"columns": keys, "data": [_operators_column([e[key] for e in v]) if key == "operators"
                                                else [e[key] for e in v] for key in keys]}
        else:
            out[k] = v.tolist() if isinstance(v, np.ndarray) else v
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
    for key in ("cells", "values", "fitness"):
        run[key] = np.asarray(run[key], dtype=np.int64 if key == "cells" else np.float64)
    shape = run.pop("values_float32", None)
    if shape is not None:  # shortest decimals of float32s: back to the same float32s, then the doubles they were
        run["values"] = run["values"].astype(np.float32).astype(np.float64).reshape(shape)
    run["folder"] = None
    return run


#: the resolutions a summary's logs can have (:func:`write`)
RESOLUTIONS = ("iteration", "loop")


def write(runs_folder, out, jobs=None, keep=None, studies=None, resolution: str = "iteration") -> Path:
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
    recorded in the file as ``"resolution"``."""
    if resolution not in RESOLUTIONS:
        raise ValueError(f"resolution must be one of {', '.join(RESOLUTIONS)}; got {resolution!r}")
    if (keep is None) != (studies is None) or (keep is not None and jobs is None):
        raise ValueError("write: keep (the jobs of some studies of the plan) goes with their names, studies, "
                         "and with the plan's jobs")
    runs_folder = Path(runs_folder)
    prov_path = runs_folder / PROVENANCE
    if not prov_path.exists():
        raise PrecomputedError(f"{runs_folder} has no {PROVENANCE}: make the runs with "
                               "`python -m thesislib chapter5 ... --run`, which records how they were made")
    provenance = json.loads(prov_path.read_text(encoding="utf-8"))
    check_provenance(provenance, prov_path)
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
        runs = [r for r in runs if r["loops"] >= planned[summary_name(r)]]
        missing = sorted(set(planned) - {summary_name(r) for r in runs})
        if not runs:
            raise PrecomputedError(f"{runs_folder}: none of its runs has finished the loops of its plan yet "
                                   f"({len(missing)} to go)")
    data = {"format": SUMMARY_FORMAT, "provenance": provenance,
            "written": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "runs": [_jsonable(dict(r, log=per_loop(r["log"])) if resolution == "loop" else r) for r in runs],
            "resolution": resolution, **({"missing": missing} if missing else {}),
            **({"studies": list(studies)} if studies is not None else {})}
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, json.dumps(data, separators=(",", ":")))
    return out


def file_studies(path) -> list[str] | None:
    """The studies of its folder's plan a file holds (written with ``summarise --study``), ``None`` for all."""
    return load_checked(Path(path), _SUMMARY_READS, "chapter5").get("studies")


def missing_runs(path) -> list[str]:
    """The runs a file made in parts does not hold yet (its ``"missing"``; empty for a complete file)."""
    return list(load_checked(Path(path), _SUMMARY_READS, "chapter5").get("missing", []))


def wall_seconds(calls: list[dict]) -> float:
    """The wall time the recorded ``calls`` took together: the length of the union of their
    ``[started, finished]`` intervals (calls that ran at the same time, as two collections on two cores
    do, count once; the gaps between sessions not at all). Whole seconds, as the records give them."""
    spans = sorted((_dt.datetime.fromisoformat(c["started"]), _dt.datetime.fromisoformat(c["finished"]))
                   for c in calls)
    total, end = 0.0, None
    for a, b in spans:
        if end is None or a > end:
            total += (b - a).total_seconds()
            end = b
        elif b > end:
            total += (b - end).total_seconds()
            end = b
    return total


def check_provenance(provenance, where, command: str = "chapter5") -> None:
    """A :class:`PrecomputedError` naming what is wrong if ``provenance`` (read from ``where``) is not a
    record of ``python -m thesislib <command>`` calls in :data:`FORMAT` (both chapters' files)."""
    if not isinstance(provenance, dict) or provenance.get("format") != FORMAT:
        raise PrecomputedError(f"{where}: provenance format {provenance.get('format') if isinstance(provenance, dict) else None!r}, "
                               f"expected {FORMAT}")
    calls = provenance.get("calls")
    if not isinstance(calls, list) or not calls:
        raise PrecomputedError(f"{where}: the provenance records no call of `{command} --run`")
    for i, call in enumerate(calls):
        for key, kind in _CALL_KEYS.items():
            if not isinstance(call.get(key), kind if kind is not float else (int, float)):
                raise PrecomputedError(f"{where}: call {i} of the provenance lacks {key!r} ({kind.__name__})")
        if call.get("state", "done") not in CALL_STATES:
            raise PrecomputedError(f"{where}: call {i} of the provenance has state {call['state']!r}; "
                                   f"allowed: {', '.join(CALL_STATES)}")
        if not call["command"].startswith(f"python -m thesislib {command}"):
            raise PrecomputedError(f"{where}: call {i} ran {call['command']!r}, not `python -m thesislib {command}`")


def load_checked(path: Path, fmt, command: str) -> dict:
    """A committed results file as a dict, after checking its format (``fmt``) and that its provenance
    records calls of ``python -m thesislib <command>``; a :class:`PrecomputedError` names what is wrong."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise PrecomputedError(f"{path} cannot be read ({type(err).__name__}: {err})") from None
    allowed = fmt if isinstance(fmt, tuple) else (fmt,)
    if not isinstance(data, dict) or data.get("format") not in allowed:
        raise PrecomputedError(f"{path}: format {data.get('format') if isinstance(data, dict) else None!r}, "
                               f"expected {' or '.join(map(repr, allowed))}")
    check_provenance(data.get("provenance"), path, command=command)
    return data


def shown_command(call: dict) -> str:
    """A recorded call's command as a reader is shown it: the runs folders of the machine that ran it
    (``--out`` of a run, ``--runs``) become ``RUNS``, so a page never prints another machine's paths
    (``--out`` naming the summary file, ``*.json``, stays)."""
    return re.sub(r"(--(?:out|runs))[ =](?!\S+\.json\b)\S+", r"\1 RUNS", call["command"])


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
