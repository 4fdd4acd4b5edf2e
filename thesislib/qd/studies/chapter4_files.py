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
"""

from __future__ import annotations

import datetime as _dt
import json
from pathlib import Path

from ...files import atomic_write_text
from ..io.checkpoints import CheckpointError, resume
from ..io.precomputed import PROVENANCE, PrecomputedError, _check_provenance, load_checked
from .chapter4 import chapter4_plan, collection_config, collection_finished, select4, study_folder
from .chapter4_models import collection_diagnostics

__all__ = ["FORMAT4", "write", "read", "plan_of"]

FORMAT4 = "chapter4-1"


def plan_of(provenance: dict):
    """The :class:`~thesislib.qd.studies.chapter4.Chapter4Plan` a runs folder was made with."""
    try:
        return select4(chapter4_plan(provenance["scale"]), provenance["studies"], int(provenance["budget_factor"]))
    except (KeyError, TypeError, ValueError) as err:
        raise PrecomputedError(f"the provenance does not name a chapter-4 plan ({err})") from None


def write(runs_folder, out) -> Path:
    """Summarise the chapter-4 runs folder ``runs_folder`` into the JSON file ``out``; every collection
    of the plan must be finished (a missing one is named)."""
    runs_folder = Path(runs_folder)
    prov_path = runs_folder / PROVENANCE
    if not prov_path.exists():
        raise PrecomputedError(f"{runs_folder} has no {PROVENANCE}: make the collections with "
                               "`python -m thesislib chapter4 ... --run`, which records how they were made")
    provenance = json.loads(prov_path.read_text(encoding="utf-8"))
    _check_provenance(provenance, prov_path, command="chapter4")
    plan = plan_of(provenance)
    collections = []
    for st in plan.studies:
        archives = {}
        for condition in st.conditions:
            for seed in range(st.seeds):
                folder = study_folder(st, collection_config(st.env, condition, seed, st.budget,
                                                            checkpoint_every=st.checkpoint_every))
                try:
                    run = resume(runs_folder / folder)
                except CheckpointError as err:
                    raise PrecomputedError(f"collection {folder} of study {st.name} is missing: {err}") from None
                if not collection_finished(run, st):
                    raise PrecomputedError(f"collection {folder} is unfinished for study {st.name} (loop "
                                           f"{run.loop}, {run.archive.size} elites): run the same chapter4 "
                                           "command again")
                archives[(condition, seed)] = (folder, run)
        n_equal = min(run.archive.size for _, run in archives.values())
        for (condition, seed), (folder, run) in archives.items():
            entry = {"study": st.name, "env": st.env, "condition": condition, "seed": seed, "folder": folder,
                     "evaluations": int(run.evaluations), "stop_size": st.stop_size,
                     "timing": {k: round(float(v), 3) for k, v in run.timing.items()},
                     **collection_diagnostics(run.archive, run.log, n_equal, seed), "models": {}}
            if condition in st.studied:
                for model in st.models:
                    path = runs_folder / folder / "models" / f"{model}.json"
                    if not path.exists():
                        raise PrecomputedError(f"{path} is missing: run the same chapter4 command again (its "
                                               "model jobs resume)")
                    entry["models"][model] = json.loads(path.read_text(encoding="utf-8"))
            collections.append(entry)
    data = {"format": FORMAT4, "provenance": provenance,
            "written": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"), "collections": collections}
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, json.dumps(data, separators=(",", ":")))
    return out


_ENTRY_KEYS = {"study": str, "condition": str, "seed": int, "evaluations": int, "size": int, "log": list,
               "sigma_equal": float, "n_equal": int, "models": dict}


def read(path) -> tuple[list[dict], dict]:
    """``(collections, provenance)`` from a file of :func:`write`."""
    path = Path(path)
    data = load_checked(path, FORMAT4, "chapter4")
    collections = data.get("collections")
    if not isinstance(collections, list) or not collections:
        raise PrecomputedError(f"{path} holds no collections")
    for i, c in enumerate(collections):
        for key, kind in _ENTRY_KEYS.items():
            if not isinstance(c.get(key), kind if kind is not float else (int, float)):
                raise PrecomputedError(f"{path}: collection {i} lacks {key!r} ({kind.__name__})")
    return collections, data["provenance"]
