import concurrent.futures as cf

import gymnasium as gym
import numpy as np
import pytest

from thesislib.envs.descriptors import GridDescriptor, wall_code
from thesislib.envs.registry import ENVIRONMENTS, env_info, make_env
from thesislib.evaluation import evaluate
from thesislib.evaluation.executors import as_executor, worker_count
from thesislib.policies import MLPSpec, init_glorot, init_uniform
from thesislib.seeding import make_rng

SIZES = {"walker": (26, 4, 2052, 50_000), "kicker": (30, 4, 2180, 10_000), "striker2d": (14, 3, 1635, 15_300),
         "panda": (24, 7, 2087, 15_300)}


@pytest.mark.parametrize("name", sorted(SIZES))
def test_observation_action_and_parameter_sizes(name):
    obs_dim, act_dim, n_params, cells = SIZES[name]
    import thesislib.envs.gym_envs  # noqa: F401  (registers the gymnasium ids)

    env = gym.make(env_info(name).gym_id).unwrapped
    obs, _ = env.reset()
    assert obs.shape == (obs_dim,)
    obs, *_ = env.step(np.zeros(act_dim))
    assert obs.shape == (obs_dim,) and np.all(np.isfinite(obs))
    assert env_info(name).policy.n_params == n_params
    assert env.descriptor.n_cells == cells


def test_seventeen_wall_codes_from_hand_made_sequences():
    S, E, N, W = range(4)
    assert wall_code([]) == 0
    assert [wall_code([w]) for w in (S, E, N, W)] == [1, 2, 3, 4]
    assert wall_code([S, S, S]) == 1
    assert wall_code([S, E]) == 5 and wall_code([S, N]) == 6 and wall_code([S, W]) == 7
    assert wall_code([E, S]) == 8 and wall_code([E, N]) == 9 and wall_code([E, W]) == 10
    assert wall_code([W, S, E]) == 14 and wall_code([W, N]) == 16
    assert wall_code([N, N, W, S]) == wall_code([N, W]) == 13
    codes = {wall_code([a, b]) for a in range(4) for b in range(4) if a != b} | {wall_code([a]) for a in range(4)} | {0}
    assert codes == set(range(17))
    with pytest.raises(ValueError, match="wall ids"):
        wall_code([5])


def test_striker_descriptor_layout():
    d = make_env("striker2d").descriptor
    assert d.index([0, -0.465, -0.965]) == 0
    assert d.index([3, 1.465, 0.965]) == 3 * 900 + 29 * 30 + 29
    assert d.index([16, 5.0, -5.0]) == 16 * 900 + 29 * 30  # clipped into range
    walker = GridDescriptor(("a", "b"), (0.0, 0.0), (1.0, 1.0), (5, 10))
    assert walker.index([0.99, 0.01]) == 4 * 10 + 0  # row-major, correct strides


def test_policy_flatten_round_trip_and_initialisers():
    spec = MLPSpec(26, 4)
    theta = init_uniform(spec, 1, make_rng(0, "p"))[0]
    np.testing.assert_array_equal(spec.flatten(spec.unflatten(theta)), theta)
    W0, b0 = spec.unflatten(theta)[0]
    assert W0.shape == (26, 32) and b0.shape == (32,)
    g = init_glorot(spec, 4000, make_rng(0, "g"))
    assert abs(g[:, : 27 * 32].std() - np.sqrt(1 / (27 + 32))) < 0.005
    assert np.abs(init_uniform(spec, 10, make_rng(0, "u"))).max() <= 1.0


@pytest.fixture(scope="module")
def batches():
    rng = make_rng(3, "evaluate-test")
    return {name: init_uniform(env_info(name).policy, 4, rng) for name in SIZES}


@pytest.mark.parametrize("name", sorted(SIZES))
def test_evaluation_is_deterministic_in_any_order(name, batches):
    P = batches[name]
    a = evaluate(name, P)
    b = evaluate(name, P[::-1])
    assert all(x.same_as(y) for x, y in zip(a.items, b.items[::-1]))
    assert a.n_failed == 0 and np.all(a.fitness < 0) and np.all(a.cells >= 0)


def test_panda_episodes_last_more_than_one_step(batches):
    lengths = evaluate("panda", batches["panda"]).lengths
    assert np.all(lengths > 1) and lengths.max() > 20


@pytest.mark.long  # seconds: out of make test-fast
def test_same_results_through_a_process_pool_and_dask(batches):
    from distributed import Client, LocalCluster

    P = np.vstack([batches["striker2d"], batches["striker2d"][:1] * 0.5])
    serial = evaluate("striker2d", P)
    with cf.ProcessPoolExecutor(2) as pool:
        pooled = evaluate("striker2d", P, executor=pool, chunksize=2)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        dasked = evaluate("striker2d", P, executor=client, chunksize=1)
        defaulted = evaluate("striker2d", P, executor=client)  # chunks sized by the cluster's 2 worker threads
        assert worker_count(as_executor(client)) == 2
    for other in (pooled, dasked, defaulted):
        assert all(x.same_as(y) for x, y in zip(serial.items, other.items))


def test_default_chunks_follow_the_executors_worker_count():
    """Four tasks per worker: a pool's workers, a Dask cluster's threads (a 16-thread cluster was given
    8 tasks per batch when the count fell back to 2), one task in process."""
    assert worker_count(None) == 1
    with cf.ThreadPoolExecutor(3) as pool:
        assert worker_count(pool) == 3
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=3, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        assert worker_count(as_executor(client)) == 3


def test_nan_policies_are_counted_failures(batches):
    P = batches["kicker"].copy()
    P[1, 7] = np.nan
    P[2, 0] = np.inf
    out = evaluate("kicker", P)
    assert out.n_failed == 2 and out.failure_reasons["non-finite parameters"] == 2
    assert out.cells[1] == -1 and out.ok.tolist() == [True, False, False, True]


def test_simulator_errors_are_counted_failures(batches, monkeypatch):
    from thesislib.envs import striker2d

    def broken(self, action):
        raise RuntimeError("Box2D assertion")

    monkeypatch.setattr(striker2d.Striker2DEnv, "step", broken)  # the stepped engine (the lean one: test_lean_engine)
    out = evaluate("striker2d", batches["striker2d"][:2], engine="gymnasium")
    assert out.n_failed == 2 and "Box2D assertion" in out[0].reason


def test_mixed_scale_and_normalised_observations():
    """§5.4.1: the original (raw) Kicker is the mixed-scale one; the normal Kicker normalises its
    external elements; the mixed-scale Walker multiplies its absolute position by 100."""
    normal, mixed = (make_env(n) for n in ("kicker", "kicker-mixed"))
    z, m = (e.reset()[0] for e in (normal, mixed))
    np.testing.assert_allclose(z[:24], m[:24])
    assert np.all((z[24:28] >= 0) & (z[24:28] <= 1)) and m[24] > 40  # raw hull x near 44.3
    walker, walker_mixed = (make_env(n) for n in ("walker", "walker-mixed"))
    w, wm = (e.reset()[0] for e in (walker, walker_mixed))
    np.testing.assert_allclose(wm[24:26], 100 * w[24:26])


def test_bad_input_is_a_clear_error(batches):
    with pytest.raises(ValueError, match="valid names: walker, walker-mixed"):
        evaluate("hopper", batches["walker"])
    with pytest.raises(ValueError, match="length 2052"):
        evaluate("walker", np.zeros((2, 100)))
    with pytest.raises(TypeError, match="concurrent.futures.Executor"):
        evaluate("walker", batches["walker"], executor="pool")
    assert len(ENVIRONMENTS) == 7


@pytest.mark.parametrize("name", sorted(SIZES))
def test_every_environment_renders_and_draws_a_rollout_strip(name, batches):
    from thesislib.evaluation.pictures import render_frame, rollout_frames

    env = make_env(name)
    env.reset()
    frame = render_frame(env, 120, 90)
    assert frame.shape == (90, 120, 3) and frame.dtype == np.uint8 and frame.std() > 1
    frames, ev = rollout_frames(name, batches[name][0], every=10, max_frames=3, width=80, height=60)
    assert 1 <= len(frames) <= 3 and ev.ok and ev.trace.shape[1] == 2


def test_pictures_follow_what_an_environment_offers_not_its_class_name():
    """render_frame asks the instance (render_rgb, a Box2D world with view_limits and highlighted_bodies)."""
    from thesislib.evaluation.pictures import render_frame

    kicker = make_env("kicker")
    kicker.reset()
    orange = lambda img: int(((img[..., 0] > 200) & (img[..., 1] > 120) & (img[..., 1] < 190)  # noqa: E731
                              & (img[..., 2] < 60)).sum())
    assert orange(render_frame(kicker, 160, 120)) > 0  # the ball, listed by highlighted_bodies()
    kicker.highlighted_bodies = lambda: ()
    assert orange(render_frame(kicker, 160, 120)) == 0

    class Painted:  # any object with render_rgb draws itself
        def render_rgb(self, width, height):
            return np.full((height, width, 3), 7, dtype=np.uint8)

    assert (render_frame(Painted(), 20, 10) == 7).all() and render_frame(Painted(), 20, 10).shape == (10, 20, 3)

    class Blank:
        pass

    with pytest.raises(TypeError, match="Blank cannot be drawn: give it a render_rgb"):
        render_frame(Blank())
