"""The compiled and lean Box2D engines give the gymnasium engine's episodes bit for bit, and lose no failure.

Sample sizes follow the scale: at smoke (CI) 12 U(-1, 1) and 12 Glorot policies
per environment plus the elites of a smoke MAP-Elites run; at book scale
(``THESISLIB_SCALE=book pytest tests/envs/test_lean_engine.py``) 300 + 300 and the
elites of a book-scale run, as the rollout issues ask.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from thesislib import scale
from thesislib.envs import compiled_box2d
from thesislib.envs.registry import ENGINES, class_of, env_info, make_env
from thesislib.evaluation import evaluate
from thesislib.policies import init_glorot, init_uniform
from thesislib.qd.core.emitters import IsoEmitter
from thesislib.qd.core.loop import MapElites
from thesislib.qd.studies.chapter4 import collection_budget
from thesislib.seeding import make_rng

IDENTITY_ENVS = ("walker", "kicker", "kicker-mixed", "walker-normal", "striker2d")
N_RANDOM = scale.pick(smoke=12, book=300, full=300)


FAST = ("compiled", "lean")  # the engines checked against the reference


def test_the_compiled_engine_is_built_where_a_compiler_is():
    """`make venv` builds it; without a compiler every test here runs the lean engine under its name, and the
    fallback tests below cover that path."""
    from thesislib.envs import build_compiled

    try:
        build_compiled.compiler()
    except build_compiled.BuildError as err:
        pytest.skip(f"{err}: the compiled engine runs the lean one")
    assert compiled_box2d.available(), compiled_box2d.UNAVAILABLE


def test_the_extension_runs_its_own_box2d_and_hides_it():
    """Its Box2D is compiled in and hidden (none of its symbols can meet the wheel's), it does not link the
    wheel's binary, and the self-check the build ran passes on the installed extension."""
    import ctypes

    from thesislib.envs import build_compiled

    if not compiled_box2d.available():
        pytest.skip("the extension is not built here")
    lib = ctypes.CDLL(str(build_compiled.EXTENSION))
    assert hasattr(lib, "PyInit__box2d_episodes")
    for symbol in ("_ZN7b2World4StepEfii", "_ZN7b2WorldC1ERK6b2Vec2", "_ZN13b2ContactSolverC1EP16b2ContactSolverDef"):
        assert not hasattr(lib, symbol), symbol
    assert b"_Box2D.cpython" not in build_compiled.EXTENSION.read_bytes()  # no DT_NEEDED / rpath entry for it
    assert compiled_box2d._ext.BOX2D_VERSION == (2, 3, 0)  # b2_version in the box2d-py 2.3.8 sources
    from thesislib.envs.engine_check import self_check

    assert self_check(n=2) is None


def test_the_build_checks_a_new_extension_in_a_fresh_process(tmp_path):
    """What build_compiled does before it installs a build: the episodes of the extension at a path, loaded
    in a spawned child in place of the installed one (a copy of the installed one here), against the lean
    engine's; a file that is no extension is refused with the child's reason."""
    from thesislib.envs import build_compiled

    if not compiled_box2d.available():
        pytest.skip("the extension is not built here")
    copy = tmp_path / build_compiled.EXTENSION.name
    copy.write_bytes(build_compiled.EXTENSION.read_bytes())
    build_compiled._self_check(copy)  # identical: no error
    bad = tmp_path / ("not-an-extension" + "".join(build_compiled.EXTENSION.suffixes))
    bad.write_bytes(b"not an ELF file")
    with pytest.raises(build_compiled.BuildError, match="the new extension's episodes are not the lean engine's"):
        build_compiled._self_check(bad)


def test_a_chain_shape_is_refused_with_a_clear_error():
    from Box2D import b2ChainShape, b2FixtureDef

    if not compiled_box2d.available():
        pytest.skip("the extension is not built here")
    chain = b2FixtureDef(shape=b2ChainShape(vertices=[(0, 0), (1, 0), (2, 1)]))
    plain = chain
    with pytest.raises(ValueError, match="polygon, edge or circle"):
        compiled_box2d._ext.BipedParts([chain], plain, plain, plain)


def _assert_identical(name: str, params: np.ndarray) -> None:
    ref = evaluate(name, params, engine="gymnasium")
    for engine in FAST:
        fast = evaluate(name, params, engine=engine)
        different = [i for i, (a, b) in enumerate(zip(ref.items, fast.items)) if not a.same_as(b)]
        assert not different, (f"{name}, {engine}: {len(different)} of {len(params)} evaluations differ, first "
                               f"policy {different[0]}: {ref[different[0]]} vs {fast[different[0]]}")
        assert ref.n_failed == 0 and len(fast) == len(params)
        assert all(e.trace.shape[0] >= 2 for e in fast.items)  # traces were compared, not empty


@pytest.mark.parametrize("name", IDENTITY_ENVS)
def test_random_and_glorot_policies_give_identical_evaluations(name):
    spec = env_info(name).policy
    rng = make_rng(0, "lean-identity", name)
    params = np.concatenate([init_uniform(spec, N_RANDOM, rng), init_glorot(spec, N_RANDOM, rng)])
    _assert_identical(name, params)


@pytest.mark.long  # seconds: out of make test-fast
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


@pytest.mark.long  # seconds: out of make test-fast
def test_an_elite_run_is_the_same_archive_on_every_engine(monkeypatch):
    """The search itself: a MAP-Elites run on each engine equals the run on the gymnasium one. Each run
    wraps the original evaluate (not the previous run's wrapper) and records the engines it ran."""
    import thesislib.qd.core.loop as loop

    original = loop.evaluate

    def run(engine):
        seen = []

        def on(*args, **kwargs):
            seen.append(engine)
            return original(*args, **{**kwargs, "engine": engine})

        monkeypatch.setattr(loop, "evaluate", on)
        me = MapElites("kicker", IsoEmitter(0.1), "fitness", batch_size=20, n_init=40, seed=5)
        me.run(2)
        assert seen == [engine] * 3  # the initial batch and two iterations, all on this engine
        return me.archive.elites()

    ref = run("gymnasium")
    for engine in FAST:
        got = run(engine)
        for key in ref:
            np.testing.assert_array_equal(ref[key], got[key], err_msg=f"{engine}: {key}")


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
    for engine in ENGINES:
        out = evaluate(name, P, engine=engine)
        assert out.ok.tolist() == [True, False, False], engine
        assert out[1].reason == "non-finite parameters" and out[2].reason == "non-finite action", engine
        assert out.cells[1] == out.cells[2] == -1 and np.isnan(out.fitness[1:]).all()


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("name", ("walker", "kicker", "striker2d"))
def test_a_crashing_simulator_is_a_counted_failure_and_the_next_episode_is_clean(name, engine, monkeypatch):
    cls = class_of(env_info(name), engine)
    spec = env_info(name).policy
    P = init_uniform(spec, 3, make_rng(3, "lean-crash"))
    clean = evaluate(name, P, engine=engine)
    calls = {"n": 0}
    method = "reset" if engine == "gymnasium" else "episode"  # the gymnasium engine is stepped from reset

    def crash_once(self, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:
            raise RuntimeError("Box2D assertion failed: m_proxyCount == 0")
        return original(self, *args, **kwargs)

    original = getattr(cls, method)
    monkeypatch.setattr(cls, method, crash_once)
    out = evaluate(name, P, engine=engine)
    assert out.ok.tolist() == [True, False, True] and "Box2D assertion" in out[1].reason
    assert out[0].same_as(clean[0]) and out[2].same_as(clean[2])


def test_unknown_engine_is_a_clear_error():
    with pytest.raises(ValueError, match="engine must be one of 'compiled', 'lean', 'gymnasium'; got 'fast'"):
        evaluate("kicker", np.zeros((1, env_info("kicker").policy.n_params)), engine="fast")
    with pytest.raises(ValueError, match="engine must be one of"):
        make_env("kicker", "box2d")


def test_panda_has_one_engine():
    assert type(make_env("panda", "compiled")) is type(make_env("panda", "lean")) is type(
        make_env("panda", "gymnasium"))


_WITHOUT_EXTENSION = """
import sys
sys.modules["thesislib.envs._box2d_episodes"] = None  # as if it was never built
import numpy as np
from thesislib.envs.registry import env_info
from thesislib.evaluation import evaluate
from thesislib.policies import init_uniform
P = init_uniform(env_info("kicker").policy, 3, np.random.default_rng(0))
a, b = evaluate("kicker", P), evaluate("kicker", P, engine="compiled")
c = evaluate("kicker", P, engine="lean")
print(all(x.same_as(z) and y.same_as(z) for x, y, z in zip(a.items, b.items, c.items)))
"""


def test_without_the_extension_the_lean_engine_runs_and_one_line_says_so():
    proc = subprocess.run([sys.executable, "-c", _WITHOUT_EXTENSION], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "True"
    lines = [line for line in proc.stderr.splitlines() if "compiled Box2D engine" in line]
    assert len(lines) == 1 and "running the lean engine" in lines[0]


def test_a_build_without_a_compiler_says_so_in_one_line_and_keeps_the_extension(tmp_path):
    from thesislib.envs import build_compiled

    before = build_compiled.EXTENSION.stat().st_mtime if build_compiled.EXTENSION.exists() else None
    env = {"PATH": str(tmp_path), "HOME": str(tmp_path)}  # no c++, g++ or clang++ there
    proc = subprocess.run([sys.executable, "-m", "thesislib.envs.build_compiled", "--force"], env=env,
                          capture_output=True, text=True, check=True)
    assert proc.stderr.strip().splitlines() == [
        "thesislib: the compiled Box2D engine could not be built (no C++ compiler on PATH (c++, g++ or clang++; "
        "or set CXX)); the lean engine runs instead"]
    after = build_compiled.EXTENSION.stat().st_mtime if build_compiled.EXTENSION.exists() else None
    assert after == before
