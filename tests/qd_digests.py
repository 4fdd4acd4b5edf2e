"""Digests of the archives that chapters 4 and 5 produce at smoke scale, for fixed seeds.

``tests/data/qd_digests.json`` holds the digests recorded before the
quality-diversity core was refactored (issue 11, at commit fc2d6d7) under
``digests``, and, under ``changed``, the runs whose algorithm changed on purpose
since, each with its new digest and why. ``tests/test_qd_regression.py``
recomputes them all. To print the current digests:

    THESISLIB_SCALE=smoke python tests/qd_digests.py
"""

from __future__ import annotations

import contextlib
import dataclasses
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
    """The digest each run must give now: the recorded one, or its deliberate change (dropped runs left out)."""
    data = json.loads(FIXTURE.read_text())
    return {k: data["changed"][k]["digest"] if k in data["changed"] else v for k, v in data["digests"].items()
            if k not in data.get("dropped", {})}


def recorded(key: str) -> str:
    """The digest recorded before the refactor."""
    return json.loads(FIXTURE.read_text())["digests"][key]


def ch5_digest(config, loops: int) -> str:
    from thesislib.qd.loop import MapElites

    with old_kicker():
        run = MapElites.from_config(config).run_loops(loops)
    rows = [e.to_dict() for e in run.log]
    h = hashlib.sha256(archive_digest(run.archive.elites(), rows).encode())
    h.update(json.dumps(_ch5_mixing_ratios(rows)).encode())
    return h.hexdigest()


# The chapter-5 runs recorded at fc2d6d7 (its smoke plan), in today's API. Since then the 'kicker' of
# those runs is called 'kicker-mixed' (§5.4.1; old_kicker() puts it back under its old name, which
# its generators are seeded with), its x100 variant is gone, and the models' runs changed on purpose
# (see the fixture's "changed" entries); the old defaults (pseudo-inverse scaling, PyTorch's
# initialisation) are passed explicitly where the API still offers them.
_OLD_BUDGET = dict(n_init=40, batch_size=20, iterations_per_loop=2, loops=2, latent=4, epochs=5, lr=1e-3)
_OLD_MAIN = ("poms", "mape-iso", "mape-isolinedd", "dde", "poms-pca", "poms-no-jacobian", "ps-uniform")


@contextlib.contextmanager
def old_kicker():
    """The registry with 'kicker' naming the original (raw) Kicker, as it did when the digests were recorded."""
    from thesislib.envs import registry

    normal = registry.ENVIRONMENTS["kicker"]
    registry.ENVIRONMENTS["kicker"] = dataclasses.replace(registry.ENVIRONMENTS["kicker-mixed"], name="kicker")
    try:
        yield
    finally:
        registry.ENVIRONMENTS["kicker"] = normal


def _old_config(env: str, method: str, seed: int, **extra):
    from thesislib.manifold import TrainConfig
    from thesislib.qd.config import RunConfig
    from thesislib.qd.methods import get_method

    b = _OLD_BUDGET
    cfg = dict(env=env, method=method, seed=seed, n_init=b["n_init"],
               batch_size=b["batch_size"], iterations_per_loop=b["iterations_per_loop"],
               train=TrainConfig(lr=b["lr"], max_epochs=b["epochs"], min_epochs=b["epochs"], window=b["epochs"]))
    m = get_method(method)
    if m.uses_model:
        cfg["latent"] = b["latent"]
    if m.model == "ae-fc":
        cfg["ae_init"] = "torch"
    if method in ("poms", "poms-pca"):
        cfg["scaling"] = "pinv"
    cfg.update(extra)
    return RunConfig(**cfg)


def ch5_jobs():
    """``[(key, config, loops), ...]``: the recorded chapter-5 runs."""
    L = _OLD_BUDGET["loops"]
    jobs = [(f"ch5/{e}/{m}/seed-{s}", _old_config(e, m, s), L) for e in ("kicker", "striker2d") for m in _OLD_MAIN
            for s in range(2)]
    jobs += [(f"ch5/{e}/{m}/seed-0", _old_config(e, m, 0), L) for e in ("walker", "panda") for m in ("poms", "mape-iso")]
    jobs += [(f"ch5/striker2d/poms-{mx}/seed-0", _old_config("striker2d", "poms", 0, mixing=mx), L)
             for mx in ("none", "fixed", "ucb", "improvement")]
    jobs += [("ch5/kicker/ps-glorot/seed-0", _old_config("kicker", "ps-glorot", 0), L),
             ("ch5/kicker/poms/seed-0-transpose", _old_config("kicker", "poms", 0, scaling="transpose"), L)]
    return jobs


def compute() -> dict[str, str]:
    out = {f"ch4/{env}/{cond}": ch4_digest(env, cond) for env, cond in CH4_RUNS}
    out.update({key: ch5_digest(config, loops) for key, config, loops in ch5_jobs()})
    return out


def ch4_digest(env: str, cond: str) -> str:
    from thesislib.qd.collection_study import collection_budget, run_collection

    with old_kicker():
        archive, log = run_collection(env, cond, 0, collection_budget("smoke"))
    return archive_digest(archive.elites(), [e.to_dict() for e in log])


if __name__ == "__main__":
    print(json.dumps(compute(), indent=1, sort_keys=True))
