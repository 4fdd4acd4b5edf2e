"""Digests of the archives that chapters 4 and 5 produce at smoke scale, for fixed seeds.

``tests/data/qd_digests.json`` holds the digests recorded before the
quality-diversity core was refactored (issue 11, at commit fc2d6d7) under
``digests``, and, under ``changed``, the runs whose algorithm changed on purpose
since, each with its new digest and why. ``tests/test_qd_regression.py``
recomputes them all. To print the current digests:

    THESISLIB_SCALE=smoke python tests/qd_digests.py
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

FIXTURE = Path(__file__).parent / "data" / "qd_digests.json"
CH4_RUNS = [(env, cond) for env in ("kicker", "striker2d") for cond in ("fitness", "random", "neighbour-different",
                                                                        "hybrid")]
ARRAYS = ("params", "values", "fitness", "iteration", "ids", "parents", "cells")


def archive_digest(elites: dict, log_rows: list[dict]) -> str:
    """sha256 of the elites' arrays (storage order) and of the log's counters and coverage."""
    h = hashlib.sha256()
    for k in ARRAYS:
        h.update(np.ascontiguousarray(elites[k]).tobytes())
    for row in log_rows:
        h.update(json.dumps({k: row[k] for k in ("evaluations", "size", "coverage", "failed")}, sort_keys=True).encode())
    return h.hexdigest()


def _ch5_mixing_ratios(log_rows: list[dict]) -> list:
    return [None if r.get("mixing_ratio") is None or r["mixing_ratio"] != r["mixing_ratio"] else r["mixing_ratio"]
            for r in log_rows]


def expected() -> dict[str, str]:
    """The digest each run must give now: the recorded one, or its deliberate change."""
    data = json.loads(FIXTURE.read_text())
    return {k: data["changed"][k]["digest"] if k in data["changed"] else v for k, v in data["digests"].items()}


def recorded(key: str) -> str:
    """The digest recorded before the refactor."""
    return json.loads(FIXTURE.read_text())["digests"][key]


def ch5_digest(config, loops: int) -> str:
    from thesislib.qd.loop import MapElites

    run = MapElites.from_config(config).run_loops(loops)
    rows = [e.to_dict() for e in run.log]
    h = hashlib.sha256(archive_digest(run.archive.elites(), rows).encode())
    h.update(json.dumps(_ch5_mixing_ratios(rows)).encode())
    return h.hexdigest()


def ch5_key(config) -> str:
    from thesislib.qd.runs import run_name

    return f"ch5/{run_name(config)}" + ("-transpose" if config.scaling == "transpose" else "")


def ch5_jobs():
    from thesislib.qd.chapter5_plan import chapter5_jobs, chapter5_plan, run_config, search_budget

    sb = search_budget("smoke")
    jobs = chapter5_jobs(sb, chapter5_plan("smoke"))
    return jobs + [(run_config("kicker", "ps-glorot", 0, sb), sb.loops),
                   (run_config("kicker", "poms", 0, sb, scaling="transpose"), sb.loops)]


def compute() -> dict[str, str]:
    out = {f"ch4/{env}/{cond}": ch4_digest(env, cond) for env, cond in CH4_RUNS}
    out.update({ch5_key(config): ch5_digest(config, loops) for config, loops in ch5_jobs()})
    return out


def ch4_digest(env: str, cond: str) -> str:
    from thesislib.qd.collection_study import collection_budget, run_collection

    archive, log = run_collection(env, cond, 0, collection_budget("smoke"))
    return archive_digest(archive.elites(), [e.to_dict() for e in log])


if __name__ == "__main__":
    print(json.dumps(compute(), indent=1, sort_keys=True))
