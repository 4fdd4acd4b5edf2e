"""Every smoke-scale run of chapters 2-5 gives the digest recorded under the numeric pins (issues 11, 19).

The digests (``tests/qd_digests.py``, fixture ``tests/data/qd_digests.json``) are those of the
pinned level of :mod:`thesislib.dispatch`, the same on every CPU that reaches it; the fixture
keeps the history (fc2d6d7's digests on one CPU, the deliberate changes since) and, per entry,
why the pinned digest differs from it. Where an algorithm changed on purpose, a test shows that
undoing exactly that change (``qd_digests.REVERTS``) gives the earlier digest back.
"""

import pytest

import qd_digests as D

pytestmark = pytest.mark.long  # minutes in all: left out of `make test-fast`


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


@pytest.mark.parametrize("key", sorted(D.EXTRA))
def test_gp_searches_and_models_are_unchanged(key, expected):
    """Chapter 2's GP posterior, chapter 3's searches (MuJoCo) and chapter 4's model study."""
    assert D.EXTRA[key]() == expected[key]


@pytest.mark.parametrize("key", sorted(D.EVAL))
def test_every_environment_and_engine_evaluates_as_before_the_new_layout(key):
    """One batch per environment and engine (a NaN policy among them): the same as at 4ae4e5b (issue 20);
    the compiled engine's the same as the lean engine's there."""
    assert D.EVAL[key]() == D.expected_eval(key)


@pytest.mark.parametrize("revert", sorted(D.REVERTS))
def test_each_deliberate_change_is_the_only_difference(revert, expected):
    """Random search no longer draws parents it ignores; PoMS-PCA computes its errors in torch; the first
    autoencoder trains on the whole initial collection and latent steps go through the Gram matrix.
    Undoing one change gives the archives recorded for it, and the change does alter them."""
    jobs = D._revert_jobs(revert)
    assert jobs
    with D.REVERTS[revert]():
        got = {key: D.ch5_digest(config, loops) for key, config, loops in jobs}
    assert got == {key: D.recorded(key, revert) for key in got}
    assert all(got[key] != expected[key] for key in got)


def test_a_machine_class_keeps_its_own_digests_only_where_a_torch_autoencoder_trains():
    """The fixture's ``machines`` (``qd_digests.machine_class``) may differ from the pinned digests only
    for runs that train a torch autoencoder: chapter 4's model study, PoMS and its variants but PoMS-PCA
    (numpy's SVD), DDE, and the claims of the notebooks that train them; each class says why and where
    it was recorded. Rollouts, GPs, PCA and every model-free run must be the same bits on every machine."""
    import json

    machines = json.loads(D.FIXTURE.read_text()).get("machines", {})

    def trains_torch(key: str) -> bool:
        if key == "ch4/models" or key in ("claims/03_parameter_manifolds", "claims/04_policy_manifold_search",
                                          "claims/05_your_own_problem"):
            return True
        parts = key.split("/")
        return parts[0] == "ch5" and (parts[2] == "dde" or parts[2].startswith("poms")) and parts[2] != "poms-pca"

    for name, m in machines.items():
        assert m["cpu_model"] and m["why"] and m["recorded"], name
        keys = set(m.get("digests", {})) | set(m.get("layout", {})) | {k for r in m.get("reverted", {}).values() for k in r}
        assert keys and all(trains_torch(k) for k in keys), (name, sorted(k for k in keys if not trains_torch(k)))
