"""Digests of the archives that chapters 4 and 5 produce at smoke scale, for fixed seeds.

``tests/data/qd_digests.json`` holds, under ``pinned``, the digest every run must give on any
machine with the numeric pins of :mod:`thesislib.dispatch` (issue 19; each entry says why it
differs from the history below it), and the history: under ``digests`` the digests recorded before
the quality-diversity core was refactored (issue 11, at commit fc2d6d7, on one CPU, unpinned), under
``changed`` the runs whose algorithm changed on purpose since, each with its new digest and why.
``tests/qd/test_regression.py`` recomputes them all; ``tests/test_dispatch.py`` recomputes them under
the code paths other CPUs would pick. ``REVERTS`` undo the deliberate changes, so a test can show
that undoing exactly one gives the earlier archive back.

    THESISLIB_SCALE=smoke python tests/qd_digests.py            # print the current digests (JSON)
    THESISLIB_SCALE=smoke python tests/qd_digests.py --reverts  # the same with each revert applied
    THESISLIB_SCALE=smoke python tests/qd_digests.py --settings # with what each library ran (dispatch.settings)
"""

from __future__ import annotations

import thesislib  # noqa: F401  (first: the numeric pins, before numpy loads its kernels)

# isort: split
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
        h.update(json.dumps({k: row[k] for k in ("evaluations", "size", "coverage", "failed")},
                            sort_keys=True).encode())
    return h.hexdigest()


def _ch5_mixing_ratios(log_rows: list[dict]) -> list:
    return [None if r.get("mixing_ratio") is None or r["mixing_ratio"] != r["mixing_ratio"] else r["mixing_ratio"]
            for r in log_rows]


def expected() -> dict[str, str]:
    """The digest each run must give now at the pinned level (``pinned.digests``), on every CPU."""
    data = json.loads(FIXTURE.read_text())
    return {k: v["digest"] for k, v in data["pinned"]["digests"].items()}


def history() -> dict[str, str]:
    """The digests of fc2d6d7 with their deliberate changes (one CPU, unpinned; dropped runs left out)."""
    data = json.loads(FIXTURE.read_text())
    return {k: data["changed"][k]["digest"] if k in data["changed"] else v for k, v in data["digests"].items()
            if k not in data.get("dropped", {})}


def recorded(key: str, revert: str) -> str:
    """The digest of ``key`` with the deliberate change ``revert`` undone (:data:`REVERTS`), under the pins."""
    return json.loads(FIXTURE.read_text())["pinned"]["reverted"][revert][key]


def ch5_digest(config, loops: int) -> str:
    from thesislib.qd import make_run

    with old_kicker():
        run = make_run(config).run_loops(loops)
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
    from thesislib.qd.methods import get_method
    from thesislib.qd.methods.config import RunConfig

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
    jobs += [(f"ch5/{e}/{m}/seed-0", _old_config(e, m, 0), L) for e in ("walker", "panda")
             for m in ("poms", "mape-iso")]
    jobs += [(f"ch5/striker2d/poms-{mx}/seed-0", _old_config("striker2d", "poms", 0, mixing=mx), L)
             for mx in ("none", "fixed", "ucb", "improvement")]
    jobs += [("ch5/kicker/ps-glorot/seed-0", _old_config("kicker", "ps-glorot", 0), L),
             ("ch5/kicker/poms/seed-0-transpose", _old_config("kicker", "poms", 0, scaling="transpose"), L)]
    return jobs


def compute() -> dict[str, str]:
    out = {f"ch4/{env}/{cond}": ch4_digest(env, cond) for env, cond in CH4_RUNS}
    out.update({key: ch5_digest(config, loops) for key, config, loops in ch5_jobs()})
    out.update({key: fn() for key, fn in EXTRA.items()})
    out.update({key: fn() for key, fn in EVAL.items()})
    return out


# Added with issue 19 (the same numbers on every machine): the numeric paths the runs above do not
# reach. Chapter 2's GP posterior and chapter 3's searches go through numpy's LAPACK (OpenBLAS), MuJoCo
# and libm; chapter 4's model study trains every model kind (the CNN's convolutions are oneDNN's
# unless turned off) and measures T(z) through the batched Jacobian.
def _bytes_digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(np.asarray(a, dtype=np.float64)).tobytes())
    return h.hexdigest()


def ch2_gp_digest() -> str:
    from thesislib.gp import ExactGP, make_kernel

    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, size=(60, 2))
    y = np.sin(3 * X[:, 0]) * np.cos(2 * X[:, 1]) + 0.05 * rng.normal(size=60)
    grid = np.stack(np.meshgrid(np.linspace(-1, 1, 40), np.linspace(-1, 1, 40)), -1).reshape(-1, 2)
    out = []
    for name in ("se", "matern52", "rq"):
        post = ExactGP(make_kernel(name, sigma_l=0.3), noise=1e-4).fit(X, y).predict(grid)
        out += [post.mean, post.var]
    return _bytes_digest(*out)


def ch3_search_digest() -> str:
    from thesislib.envs import StrikerOneShot
    from thesislib.informed import ParameterGrid, Search, SearchConfig, assess_models

    sim2, sim5 = StrikerOneShot(2), StrikerOneShot(5)
    h = hashlib.sha256()
    for method in ("informed", "random", "uidf", "bo"):
        for sim, grid, n in ((sim2, ParameterGrid.for_striker(2, 30), 20), (sim5, ParameterGrid.for_striker(5, 5), 8)):
            s = Search(sim, grid, SearchConfig(method=method, seed=1))
            recs = s.run(n)
            h.update(json.dumps([(r.index, repr(r.params)) for r in recs]).encode())
            res = assess_models(s)
            h.update(json.dumps([repr(res.mean), repr(res.std), res.n_failed]).encode())
    return h.hexdigest()


def ch4_models_digest() -> str:
    import torch

    from thesislib.envs.registry import env_info
    from thesislib.manifold import MODELS, TrainConfig, make_model, train
    from thesislib.manifold.jacobian import transformation_map
    from thesislib.qd.studies.chapter4 import collection_budget, run_collection
    from thesislib.seeding import seeded_torch

    archive, _ = run_collection("kicker", "fitness", 0, collection_budget("smoke"))
    e = archive.elites()
    spec = env_info("kicker").policy
    out = []
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        for name in MODELS:
            with seeded_torch(0):
                model = make_model(name, spec, latent=4)
            if name == "pca":
                model.fit(e["params"])
            else:
                hist = train(model, e["params"], TrainConfig(lr=1e-3, max_epochs=6, min_epochs=3, window=3),
                             order=e["ids"])
                out += [hist.train, hist.test]
            out += [v.detach().numpy() for v in model.state_dict().values()]
            out.append(transformation_map(model, e["params"], n=5)[0])
    finally:
        torch.set_num_threads(before)
    return _bytes_digest(*out)


# Added with issue 20 (the library's new layout): one evaluation batch per environment and engine,
# through the public entry point, with the failure paths (a NaN policy) and the traces.
EVAL_ENVS = ("walker", "walker-mixed", "walker-normal", "kicker", "kicker-mixed", "striker2d", "panda", "puck")


def eval_digest(env: str, engine: str) -> str:
    """sha256 of one batch (5 uniform policies and one NaN one) evaluated on ``env`` by ``engine``."""
    from thesislib.envs.registry import ENVIRONMENTS, env_info, register_env, unregister_env
    from thesislib.evaluation import evaluate
    from thesislib.policies import init_uniform

    own = env not in ENVIRONMENTS
    if own:
        register_env(env, "thesislib.examples.sliding_puck:SlidingPuck", friction=0.8)
    try:
        spec = env_info(env).policy
        params = init_uniform(spec, 3 if env == "panda" else 5, np.random.default_rng(7))
        params = np.concatenate([params, np.full((1, spec.n_params), np.nan)])
        batch = evaluate(env, params, None, engine=engine, trace=True)
    finally:
        if own:
            unregister_env(env)
    h = hashlib.sha256(_bytes_digest(batch.cells, batch.descriptors, batch.fitness, batch.lengths,
                                     batch.ok).encode())
    h.update(json.dumps([e.reason for e in batch]).encode())
    for e in batch:
        h.update(np.ascontiguousarray(e.trace, dtype=np.float64).tobytes())
    return h.hexdigest()


#: claims whose measured text is a timing (a ratio of wall times): not a digest's business
TIMING_CLAIMS = ("Exact GP inference over the whole grid after every trial is affordable",
                 "Book-keeping (AE training, Jacobians, selection, archive)")


#: a claims row's presentation fields (issue 23): where it sits, its budget, whether it was precomputed;
#: left out of the digest, which pins the numbers and verdicts
PRESENTATION = ("anchor", "budget", "fraction", "precomputed")


def claims_digest(path) -> str:
    """sha256 of a chapter's saved claims (``claims_<chapter>.json``): every row but the timing ones
    (:data:`TIMING_CLAIMS`), without the anchors (row numbers) and in a fixed order, so that moving a
    row next to its evidence in the notebook does not change it, and a changed number or verdict does."""
    rows = json.loads(Path(path).read_text(encoding="utf-8"))["claims"]
    kept = sorted(json.dumps({k: v for k, v in r.items() if k not in PRESENTATION}, sort_keys=True) for r in rows
                  if not r["claim"].startswith(TIMING_CLAIMS))
    return hashlib.sha256(json.dumps(kept).encode()).hexdigest()


def expected_layout() -> dict[str, str]:
    """The digests recorded before issue 20's new layout (``layout.digests``): evaluation batches and claims."""
    return dict(json.loads(FIXTURE.read_text())["layout"]["digests"])


def _eval_jobs():
    for env in EVAL_ENVS:
        for engine in (("compiled", "lean") if env in ("panda", "puck") else ("compiled", "lean", "gymnasium")):
            yield f"eval/{env}/{engine}", (lambda env=env, engine=engine: eval_digest(env, engine))


def expected_eval(key: str) -> str:
    """The recorded digest of an evaluation batch; the compiled engine (issue 22, after the recording) must
    give the lean engine's."""
    layout = expected_layout()
    return layout[key] if key in layout else layout[key.replace("/compiled", "/lean")]


EXTRA = {"ch2/gp-posterior": ch2_gp_digest, "ch3/searches": ch3_search_digest, "ch4/models": ch4_models_digest}
#: issue 20's evaluation batches, checked against ``layout.digests``
EVAL = dict(_eval_jobs())


def ch4_digest(env: str, cond: str) -> str:
    from thesislib.qd.studies.chapter4 import collection_budget, run_collection

    with old_kicker():
        archive, log = run_collection(env, cond, 0, collection_budget("smoke"))
    return archive_digest(archive.elites(), [e.to_dict() for e in log])




# ---- the deliberate changes since fc2d6d7, undone (each: a context manager and the runs it reverts) ----

@contextlib.contextmanager
def _random_search_draws_parents():
    """The old loop drew parents for every method, then ignored them for random search."""
    from thesislib.qd.core import emitters

    ask = emitters.RandomEmitter.ask

    def old_ask(self, archive, n, rng):
        emitters.select_parents(archive, n, rng)
        return ask(self, archive, n, rng)

    emitters.RandomEmitter.ask = old_ask
    try:
        yield
    finally:
        emitters.RandomEmitter.ask = ask


@contextlib.contextmanager
def _pca_errors_in_numpy():
    """The old PCA object's float64 numpy reconstruction errors."""
    from thesislib.qd.core import retraining

    errors = retraining.Retraining.reconstruction_errors

    def numpy_errors(self, X):
        m = self.model
        X = np.asarray(X, dtype=np.float64)
        mean, V = m.mean.numpy(), m.components.numpy()
        return np.linalg.norm(((X - mean) @ V) @ V.T + mean - X, axis=1)

    retraining.Retraining.reconstruction_errors = numpy_errors
    try:
        yield
    finally:
        retraining.Retraining.reconstruction_errors = errors


@contextlib.contextmanager
def _first_training_held_out_and_svd_route():
    """The first loop's training held out 30 % of the initial collection, and latent steps were sampled
    through the SVD of J (not the Gram matrix)."""
    from dataclasses import replace

    from thesislib.qd.core import latent as poms
    from thesislib.qd.core import retraining
    from thesislib.seeding import seed_sequence

    rule, gram = retraining.Retraining.loop_train_config, poms.decoder_gram

    def old_rule(self, loop):
        return replace(self.train_config, seed=int(seed_sequence(self.seed, "train", str(loop)).generate_state(1)[0]))

    retraining.Retraining.loop_train_config = old_rule
    poms.decoder_gram = lambda decode, z: None
    try:
        yield
    finally:
        retraining.Retraining.loop_train_config, poms.decoder_gram = rule, gram


def _revert_jobs(name: str):
    jobs = ch5_jobs()
    if name == "random-search-parents":
        return [j for j in jobs if j[1].method.startswith("ps-")]
    if name == "pca-numpy-errors":
        return [j for j in jobs if j[0] == "ch5/striker2d/poms-pca/seed-1"]
    return [j for j in jobs if j[1].manifold == "ae-fc" and j[1].method != "poms-no-jacobian" and "/seed-0" in j[0]]


REVERTS = {"random-search-parents": _random_search_draws_parents, "pca-numpy-errors": _pca_errors_in_numpy,
           "first-training-and-svd": _first_training_held_out_and_svd_route}


def compute_reverted() -> dict[str, dict[str, str]]:
    """``{revert: {key: digest}}``: each run a revert touches, computed with that change undone."""
    out = {}
    for name, undo in REVERTS.items():
        with undo():
            out[name] = {key: ch5_digest(config, loops) for key, config, loops in _revert_jobs(name)}
    return out


if __name__ == "__main__":
    import sys

    out = compute_reverted() if "--reverts" in sys.argv else compute()
    if "--settings" in sys.argv:  # what each library ran (tests/test_dispatch.py compares the cases by it)
        from thesislib import dispatch

        out = {"digests": out, "settings": dispatch.settings()}
    print(json.dumps(out, indent=1, sort_keys=True))
