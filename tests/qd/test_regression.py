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


def test_one_set_of_digests_for_every_cpu():
    """Issue 38: no machine class keeps digests of its own (the AMD EPYC's went with the vendor-dependent
    square root); every run that trains a torch autoencoder says why its digest changed then."""
    import json

    data = json.loads(D.FIXTURE.read_text())
    assert "machines" not in data
    ae_runs = {k for k, v in data["pinned"]["digests"].items() if "issue 38" in v["why"]}
    assert "ch4/models" in ae_runs and "ch5/kicker/poms/seed-0" in ae_runs
    assert all(k == "ch4/models" or k.split("/")[2].startswith(("poms", "dde")) for k in ae_runs), sorted(ae_runs)
    assert not any(k.split("/")[-2] in ("poms-pca", "mape-iso") for k in ae_runs if k.startswith("ch5/"))

