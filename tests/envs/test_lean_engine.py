"""The lean Box2D engine gives the gymnasium engine's episodes bit for bit, and loses no failure.

Sample sizes follow the scale: at smoke (CI) 12 U(-1, 1) and 12 Glorot policies
per environment plus the elites of a smoke MAP-Elites run; at book scale
(``THESISLIB_SCALE=book pytest tests/test_lean_engine.py``) 300 + 300 and the
elites of a book-scale run, as the rollout issue asks.
"""

from __future__ import annotations

import numpy as np
import pytest

from thesislib import scale
from thesislib.envs.registry import env_info, make_env
from thesislib.evaluate import evaluate
from thesislib.policies import init_glorot, init_uniform
from thesislib.qd.core.emitters import IsoEmitter
from thesislib.qd.studies.chapter4 import collection_budget
from thesislib.qd.core.loop import MapElites
from thesislib.seeding import make_rng

IDENTITY_ENVS = ("walker", "kicker", "kicker-mixed", "walker-normal", "striker2d")
N_RANDOM = scale.pick(smoke=12, book=300, full=300)


def _assert_identical(name: str, params: np.ndarray) -> None:
    ref = evaluate(name, params, engine="gymnasium")
    lean = evaluate(name, params, engine="lean")
    different = [i for i, (a, b) in enumerate(zip(ref.items, lean.items)) if not a.same_as(b)]
    assert not different, (f"{name}: {len(different)} of {len(params)} evaluations differ, first policy "
                           f"{different[0]}: {ref[different[0]]} vs {lean[different[0]]}")
    assert ref.n_failed == 0 and len(lean) == len(params)
    assert all(e.trace.shape[0] >= 2 for e in lean.items)  # traces were compared, not empty


@pytest.mark.parametrize("name", IDENTITY_ENVS)
def test_random_and_glorot_policies_give_identical_evaluations(name):
    spec = env_info(name).policy
    rng = make_rng(0, "lean-identity", name)
    params = np.concatenate([init_uniform(spec, N_RANDOM, rng), init_glorot(spec, N_RANDOM, rng)])
    _assert_identical(name, params)


@pytest.mark.parametrize("name", IDENTITY_ENVS)
def test_evolved_elites_give_identical_evaluations(name):
    """Elites of a MAP-Elites run (at this scale's chapter-4 budget) behave unlike random policies:
    longer episodes, kicks, walking. They are the policies the search keeps."""
    budget = collection_budget()
    me = MapElites(name, IsoEmitter(0.1), "fitness", batch_size=budget.batch_size, n_init=budget.n_init, seed=3)
    me.run(budget.iterations)
    elites = me.archive.elites()["params"]
    assert len(elites) >= 5
    _assert_identical(name, elites)


def test_an_elite_run_is_the_same_archive_on_both_engines(monkeypatch):
    """The search itself: a MAP-Elites run on the gymnasium engine equals the run on the lean one."""
    import thesislib.qd.core.loop as loop

    def run(engine):
        real = loop.evaluate
        monkeypatch.setattr(loop, "evaluate", lambda *a, **k: real(*a, **{**k, "engine": engine}))
        me = MapElites("kicker", IsoEmitter(0.1), "fitness", batch_size=20, n_init=40, seed=5)
        me.run(2)
        return me.archive.elites()

    a, b = run("gymnasium"), run("lean")
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_trace_false_sends_no_trajectory_and_changes_nothing_else():
    spec = env_info("kicker").policy
    P = init_uniform(spec, 4, make_rng(1, "lean-trace"))
    full, bare = evaluate("kicker", P), evaluate("kicker", P, trace=False)
    for a, b in zip(full.items, bare.items):
        assert b.trace.shape == (0, 2) and a.trace.shape[0] >= 2
        assert (a.cell, a.fitness, a.length) == (b.cell, b.fitness, b.length)
        np.testing.assert_array_equal(a.descriptor, b.descriptor)


@pytest.mark.filterwarnings("ignore:overflow encountered", "ignore:invalid value encountered")
@pytest.mark.parametrize("name", ("walker", "kicker", "striker2d"))
def test_non_finite_parameters_and_actions_are_counted_failures(name):
    spec = env_info(name).policy
    P = init_uniform(spec, 3, make_rng(2, "lean-nan"))
    P[1, 5] = np.nan
    # An output bias of 1e308 plus a hidden unit in [-1, 1] times a 1e308 weight overflows to inf.
    P[2, -spec.act_dim - 32 * spec.act_dim:] = 1e308
    for engine in ("lean", "gymnasium"):
        out = evaluate(name, P, engine=engine)
        assert out.ok.tolist() == [True, False, False], engine
        assert out[1].reason == "non-finite parameters" and out[2].reason == "non-finite action", engine
        assert out.cells[1] == out.cells[2] == -1 and np.isnan(out.fitness[1:]).all()


@pytest.mark.parametrize("name", ("walker", "kicker", "striker2d"))
def test_a_crashing_simulator_is_a_counted_failure_and_the_next_episode_is_clean(name, monkeypatch):
    cls = type(make_env(name, "lean"))
    spec = env_info(name).policy
    P = init_uniform(spec, 3, make_rng(3, "lean-crash"))
    clean = evaluate(name, P)
    calls = {"n": 0}

    def crash_once(self, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:
            raise RuntimeError("Box2D assertion failed: m_proxyCount == 0")
        return original(self, *args, **kwargs)

    original = cls.episode
    monkeypatch.setattr(cls, "episode", crash_once)
    out = evaluate(name, P)
    assert out.ok.tolist() == [True, False, True] and "Box2D assertion" in out[1].reason
    assert out[0].same_as(clean[0]) and out[2].same_as(clean[2])


def test_unknown_engine_is_a_clear_error():
    with pytest.raises(ValueError, match="engine must be one of 'lean', 'gymnasium'; got 'fast'"):
        evaluate("kicker", np.zeros((1, env_info("kicker").policy.n_params)), engine="fast")
    with pytest.raises(ValueError, match="engine must be one of"):
        make_env("kicker", "box2d")


def test_panda_has_one_engine():
    assert type(make_env("panda", "lean")) is type(make_env("panda", "gymnasium"))
