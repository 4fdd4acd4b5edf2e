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


@pytest.mark.parametrize("job", D.ch5_jobs(), ids=lambda job: job[0])
def test_chapter5_runs_are_unchanged(job, expected):
    key, config, loops = job
    assert D.ch5_digest(config, loops) == expected[key]


def test_random_search_differs_only_by_the_parents_it_no_longer_draws(monkeypatch):
    from thesislib.qd import emitters

    ask = emitters.RandomEmitter.ask

    def old_ask(self, archive, n, rng):  # the old loop drew parents for every method, then ignored them
        emitters.select_parents(archive, n, rng)
        return ask(self, archive, n, rng)

    monkeypatch.setattr(emitters.RandomEmitter, "ask", old_ask)
    for key, config, loops in D.ch5_jobs():
        if config.method.startswith("ps-"):
            assert D.ch5_digest(config, loops) == D.recorded(key), key


def test_poms_pca_differs_only_by_computing_its_errors_in_torch(monkeypatch):
    from thesislib.qd import retraining

    def numpy_errors(self, X):  # the old PCA object's float64 numpy errors
        m = self.model
        X = np.asarray(X, dtype=np.float64)
        mean, V = m.mean.numpy(), m.components.numpy()
        return np.linalg.norm(((X - mean) @ V) @ V.T + mean - X, axis=1)

    monkeypatch.setattr(retraining.Retraining, "reconstruction_errors", numpy_errors)
    key, config, loops = next(job for job in D.ch5_jobs() if job[0] == "ch5/striker2d/poms-pca/seed-1")
    assert D.ch5_digest(config, loops) == D.recorded(key)


def test_autoencoder_runs_differ_only_by_the_first_loops_training_set_and_the_gram_route(monkeypatch):
    """Holding out 30 % of the initial collection again (the old first training) and sampling latent
    steps through the SVD of J (the old route) gives the recorded archives back for every run with an
    autoencoder, except PoMS-no-jacobian, whose mixing changed."""
    from dataclasses import replace

    from thesislib.qd import poms, retraining
    from thesislib.seeding import seed_sequence

    def old_rule(self, loop):
        return replace(self.train_config, seed=int(seed_sequence(self.seed, "train", str(loop)).generate_state(1)[0]))

    monkeypatch.setattr(retraining.Retraining, "loop_train_config", old_rule)
    monkeypatch.setattr(poms, "decoder_gram", lambda decode, z: None)
    checked = 0
    for key, config, loops in D.ch5_jobs():
        if config.manifold == "ae-fc" and config.method != "poms-no-jacobian" and "/seed-0" in key:
            assert D.ch5_digest(config, loops) == D.recorded(key), key
            checked += 1
    assert checked == 11
