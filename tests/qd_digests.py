"""Digests of the archives that chapters 4 and 5 produce at smoke scale, for fixed seeds.

Recorded before the quality-diversity core was refactored (issue 11) into
``tests/data/qd_digests.json``; ``tests/test_qd_regression.py`` recomputes them.
Regenerate (only when an algorithm changes on purpose, and say so in the commit):

    THESISLIB_SCALE=smoke python tests/qd_digests.py --write
"""

from __future__ import annotations

import hashlib
import json
import sys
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


def compute() -> dict[str, str]:
    from thesislib.qd.collection_study import collection_budget, run_collection
    from thesislib.qd.chapter5_plan import chapter5_jobs, chapter5_plan, run_config, search_budget
    from thesislib.qd.loop import MapElites
    from thesislib.qd.runs import run_name

    out = {}
    budget = collection_budget("smoke")
    for env, cond in CH4_RUNS:
        archive, log = run_collection(env, cond, 0, budget)
        out[f"ch4/{env}/{cond}"] = archive_digest(archive.elites(), [e.to_dict() for e in log])
    sb = search_budget("smoke")
    jobs = chapter5_jobs(sb, chapter5_plan("smoke"))
    jobs += [(run_config("kicker", "ps-glorot", 0, sb), sb.loops), (run_config("kicker", "poms", 0, sb, scaling="transpose"), sb.loops)]
    for config, loops in jobs:
        run = MapElites.from_config(config).run_loops(loops)
        rows = [e.to_dict() for e in run.log]
        key = f"ch5/{run_name(config)}" + ("-transpose" if config.scaling == "transpose" else "")
        h = hashlib.sha256(archive_digest(run.archive.elites(), rows).encode())
        h.update(json.dumps(_ch5_mixing_ratios(rows)).encode())
        out[key] = h.hexdigest()
    return out


if __name__ == "__main__":
    digests = compute()
    if "--write" in sys.argv:
        FIXTURE.write_text(json.dumps(digests, indent=1, sort_keys=True) + "\n")
    print(json.dumps(digests, indent=1, sort_keys=True))
