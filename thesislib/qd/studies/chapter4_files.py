"""Precomputed chapter-4 results: collection diagnostics and autoencoder studies with their provenance.

``python -m thesislib chapter4 ... --run`` leaves, per study, one checkpoint
folder per collection (``<study>/<env>/mape-iso[-<add condition>]/seed-<s>``),
the autoencoder results of the collections studied (``.../models/<model>.json``)
and a ``provenance.json`` with every call (command, commit, dates, machine, wall
time). :func:`write` turns such a folder into one JSON file small enough to
commit: per collection its size curve and diagnostics
(:func:`~thesislib.qd.studies.chapter4_models.collection_diagnostics`, the
correlation spread also over the same number of elites in every collection of
a study) and its seconds in rollouts and in everything else (wall time, as the
collection's checkpoints summed it over every call: pauses of the process
included), per autoencoder its losses and T(z) summary. No parameters, no
weights. :func:`read` gives it back after checking it.

A study whose collections stop at a size (``thousand``) can also be made in
parts, on several machines or in several sessions: ``write(..., merge=True)``
adds the finished collections of a runs folder to those the file already holds
(each checked to agree where both hold it; the calls of both provenances, each once)
and lists the ones still missing. Such a collection's summary depends on no
other collection (its correlation spread is taken over the stop size's number of
elites), so a study summarised in parts equals one summarised at once.
:func:`read` refuses a file with collections missing; :func:`read_partial`
gives them with the list of the missing.
"""

from __future__ import annotations

import datetime as _dt
import json
from pathlib import Path

from ...files import atomic_write_text
from ..io.checkpoints import CheckpointError, resume
from ..io.provenance import PrecomputedError, folder_provenance, load_checked, merged_provenance
from .chapter4 import chapter4_plan, collection_config, collection_finished, select4, study_folder, study_jobs
from .chapter4_models import collection_diagnostics

__all__ = ["FORMAT4", "write", "read", "read_partial", "plan_of"]

#: chapter4-2: a file may hold only some of its plan's collections (``missing`` lists the others), and a
#: stop-size study's σ is over its stop size's elites; chapter4-1 files (complete, σ over the smallest
#: collection's size) are read as before
FORMAT4 = "chapter4-2"
_READS4 = ("chapter4-1", FORMAT4)


def plan_of(provenance: dict):
    """The :class:`~thesislib.qd.studies.chapter4.Chapter4Plan` a runs folder was made with."""
    try:
        return select4(chapter4_plan(provenance["scale"]), provenance["studies"], int(provenance["budget_factor"]))
    except (KeyError, TypeError, ValueError) as err:
        raise PrecomputedError(f"the provenance does not name a chapter-4 plan ({err})") from None


def write(runs_folder, out, merge: bool = False) -> Path:
    """Summarise the chapter-4 runs folder ``runs_folder`` into the JSON file ``out``. Every collection of
    the plan must be finished (a missing one is named), unless ``merge``: then ``out`` may already hold
    collections of the same plan (from another runs folder: another machine or session), the finished
    collections here are added to them, and the ones that neither holds are listed as missing. Only a
    study that stops its collections at a size can be made in parts (each summary then depends on its own
    collection only)."""
    runs_folder = Path(runs_folder)
    provenance = folder_provenance(runs_folder, "chapter4")
    plan = plan_of(provenance)
    if merge:
        fixed = [st.name for st in plan.studies if st.stop_size is None]
        if fixed:
            raise PrecomputedError(f"--merge makes a study in parts, which only a study run to a stop size allows "
                                   f"(each collection's summary is then its own); {', '.join(fixed)} compares its "
                                   "collections at the smallest size among them: summarise it at once")
    collections, missing = [], []
    for st in plan.studies:
        archives = {}
        for condition in st.conditions:
            for seed in range(st.seeds):
                folder = study_folder(st, collection_config(st.env, condition, seed, st.budget,
                                                            checkpoint_every=st.checkpoint_every))
                if merge and not (runs_folder / folder / "state.json").exists():
                    missing.append(folder)  # not run here (another part's, or still to run)
                    continue
                try:
                    run = resume(runs_folder / folder)
                except CheckpointError as err:
                    raise PrecomputedError(f"collection {folder} of study {st.name} is missing or damaged: "
                                           f"{err}") from None
                if not collection_finished(run, st):
                    if merge:
                        missing.append(folder)
                        continue
                    raise PrecomputedError(f"collection {folder} is unfinished for study {st.name} (loop "
                                           f"{run.loop}, {run.archive.size} elites): run the same chapter4 "
                                           "command again")
                models = {}
                if condition in st.studied:
                    paths = {m: runs_folder / folder / "models" / f"{m}.json" for m in st.models}
                    absent = [p for p in paths.values() if not p.exists()]
                    if absent and merge:
                        missing.append(folder)
                        continue
                    if absent:
                        raise PrecomputedError(f"{absent[0]} is missing: run the same chapter4 command again (its "
                                               "model jobs resume)")
                    models = {m: json.loads(p.read_text(encoding="utf-8")) for m, p in paths.items()}
                archives[(condition, seed)] = (folder, run, models)
        # the equal-size correlation spread: over the smallest collection's size, or, where collections
        # stop at a size, over that many elites (a collection's summary then depends on no other)
        n_equal = (st.stop_size if st.stop_size is not None else
                   min((run.archive.size for _, run, _ in archives.values()), default=0))
        for (condition, seed), (folder, run, models) in archives.items():
            entry = {"study": st.name, "env": st.env, "condition": condition, "seed": seed, "folder": folder,
                     "evaluations": int(run.evaluations), "stop_size": st.stop_size,
                     "timing": {k: round(float(v), 3) for k, v in run.timing.items()},
                     **collection_diagnostics(run.archive, run.log, min(n_equal, run.archive.size), seed),
                     "models": models}
            collections.append(entry)
    out = Path(out)
    if merge and out.exists():
        collections, missing, provenance = _merged(out, plan, collections, provenance)
    if not collections:
        raise PrecomputedError(f"{runs_folder} holds no finished collection of the plan "
                               f"({', '.join(st.name for st in plan.studies)}) with its autoencoder results to "
                               "summarise (a collection made with --stage collections needs --stage models too)")
    data = {"format": FORMAT4, "provenance": provenance,
            "written": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"), "collections": collections}
    if missing:
        data["missing"] = missing
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, json.dumps(data, separators=(",", ":")))
    return out


#: what a collection's summary holds that does not depend on where or when it ran (its timing, the models'
#: seconds and the call records do)
_MODEL_TIMES = ("train_seconds", "seconds")


def _results(entry: dict) -> dict:
    """``entry`` without what depends on where or when it ran, each field as its JSON text (so that a NaN
    equals a NaN)."""
    models = {m: {k: v for k, v in r.items() if k not in _MODEL_TIMES} for m, r in entry["models"].items()}
    fields = {**{k: v for k, v in entry.items() if k not in ("timing", "models")}, "models": models}
    return {k: json.dumps(v, sort_keys=True) for k, v in fields.items()}


def _merged(out: Path, plan, new: list[dict], provenance: dict):
    """``(collections, missing folders, provenance)`` of the file ``out`` and a new part (its collections
    ``new`` and its ``provenance``) together, in the plan's order, the calls by their start; the parts must
    have run the same numeric settings, and a collection in both must hold the same results (the file's
    entry is kept)."""
    old, old_prov, _ = read_partial(out)
    if plan_of(old_prov) != plan:
        raise PrecomputedError(f"{out} holds another plan ({old_prov.get('scale')} scale, studies "
                               f"{old_prov.get('studies')}, budget factor {old_prov.get('budget_factor')}) than "
                               f"this runs folder ({provenance.get('scale')}, {provenance.get('studies')}, "
                               f"{provenance.get('budget_factor')}): a study is merged only with its own parts")
    merged = merged_provenance(old_prov, provenance, out, "collections")
    by_folder = {e["folder"]: e for e in old}
    for e in new:
        mine, theirs = _results(e), _results(by_folder.get(e["folder"], e))
        if mine != theirs:
            differs = sorted(k for k in mine.keys() | theirs.keys() if mine.get(k) != theirs.get(k))
            raise PrecomputedError(f"collection {e['folder']} differs between {out} and this runs folder (in "
                                   f"{', '.join(differs)}): the same collection must give the same results; "
                                   "see `python -m thesislib dispatch --status` on both machines")
        by_folder.setdefault(e["folder"], e)
    order = [study_folder(st, config) for st in plan.studies for config, _ in study_jobs(st)]
    collections = [by_folder[f] for f in order if f in by_folder]
    return collections, [f for f in order if f not in by_folder], merged


_ENTRY_KEYS = {"study": str, "condition": str, "seed": int, "evaluations": int, "size": int, "log": list,
               "sigma_equal": float, "n_equal": int, "models": dict}


def read_partial(path) -> tuple[list[dict], dict, list[str]]:
    """``(collections, provenance, missing)`` from a file of :func:`write`: ``missing`` lists the folders of
    the plan's collections that a study made in parts does not hold yet (empty when complete)."""
    path = Path(path)
    data = load_checked(path, _READS4, "chapter4")
    collections = data.get("collections")
    if not isinstance(collections, list) or not collections:
        raise PrecomputedError(f"{path} holds no collections")
    for i, c in enumerate(collections):
        for key, kind in _ENTRY_KEYS.items():
            if not isinstance(c.get(key), kind if kind is not float else (int, float)):
                raise PrecomputedError(f"{path}: collection {i} lacks {key!r} ({kind.__name__})")
    missing = data.get("missing", [])
    if not isinstance(missing, list) or not all(isinstance(m, str) for m in missing):
        raise PrecomputedError(f"{path}: 'missing' must be a list of collection folders")
    return collections, data["provenance"], missing


def read(path) -> tuple[list[dict], dict]:
    """``(collections, provenance)`` from a file of :func:`write` that holds every collection of its plan."""
    collections, provenance, missing = read_partial(path)
    if missing:
        raise PrecomputedError(f"{path} holds {len(collections)} of {len(collections) + len(missing)} collections "
                               f"(a study made in parts; missing: {', '.join(missing[:3])}"
                               f"{', ...' if len(missing) > 3 else ''}): summarise the rest into it with "
                               "`summarise --merge`, or read it with read_partial")
    return collections, provenance
