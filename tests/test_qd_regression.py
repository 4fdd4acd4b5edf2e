"""The refactored quality-diversity core gives the archives the old loops gave (issue 11).

Digests of every smoke-scale run of chapters 4 and 5 were recorded before the
refactor (``tests/qd_digests.py``). Where an algorithm changed on purpose, the
new digest is recorded with the reason, and a test shows that undoing exactly
that change gives the old digest back.
"""

import numpy as np
import pytest

import qd_digests as D


@pytest.fixture(scope="module")
def expected():
    return D.expected()


@pytest.mark.parametrize("env,cond", D.CH4_RUNS)
def test_chapter4_collections_are_unchanged(env, cond, expected):
    assert D.ch4_digest(env, cond) == expected[f"ch4/{env}/{cond}"]


@pytest.mark.parametrize("job", D.ch5_jobs(), ids=lambda job: D.ch5_key(job[0]))
def test_chapter5_runs_are_unchanged(job, expected):
    config, loops = job
    assert D.ch5_digest(config, loops) == expected[D.ch5_key(config)]


def test_random_search_differs_only_by_the_parents_it_no_longer_draws(monkeypatch):
    from thesislib.qd import emitters
    from thesislib.qd.chapter5_plan import run_config, search_budget

    ask = emitters.RandomEmitter.ask

    def old_ask(self, archive, n, rng):  # the old loop drew parents for every method, then ignored them
        emitters.select_parents(archive, n, rng)
        return ask(self, archive, n, rng)

    monkeypatch.setattr(emitters.RandomEmitter, "ask", old_ask)
    sb = search_budget("smoke")
    for method in ("ps-uniform", "ps-glorot"):
        config = run_config("kicker", method, 0, sb)
        assert D.ch5_digest(config, sb.loops) == D.recorded(D.ch5_key(config))


def test_poms_pca_differs_only_by_computing_its_errors_in_torch(monkeypatch):
    from thesislib.qd import retraining
    from thesislib.qd.chapter5_plan import run_config, search_budget

    def numpy_errors(self, X):  # the old PCA object's float64 numpy errors
        m = self.model
        X = np.asarray(X, dtype=np.float64)
        mean, V = m.mean.numpy(), m.components.numpy()
        return np.linalg.norm(((X - mean) @ V) @ V.T + mean - X, axis=1)

    monkeypatch.setattr(retraining.Retraining, "reconstruction_errors", numpy_errors)
    sb = search_budget("smoke")
    config = run_config("striker2d", "poms-pca", 1, sb)
    assert D.ch5_digest(config, sb.loops) == D.recorded(D.ch5_key(config))
