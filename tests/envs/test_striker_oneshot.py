import math

import gymnasium as gym
import numpy as np
import pytest

from thesislib.envs import PuckProperties, StrikerOneShot
from thesislib.envs.mujoco_pictures import render_striker


@pytest.fixture(scope="module")
def sim2():
    return StrikerOneShot(2)


def test_start_pose_matches_the_original_geometry(sim2):
    # fingertip at about (-0.008, -0.053) for the 2-link and (-0.004, -0.052) for the 5-link model
    np.testing.assert_allclose(sim2.fingertip_xy(), [-0.0084, -0.0525], atol=5e-4)
    np.testing.assert_allclose(StrikerOneShot(5).fingertip_xy(), [-0.0044, -0.0518], atol=5e-4)


def test_trials_are_deterministic_and_report_polar_outcomes(sim2):
    d = [0.17453293, -1.74532925]
    a, b = sim2.run_trial(d), sim2.run_trial(d)
    assert a == b
    assert a.success and a.puck_moved
    x, y = a.puck_xy
    assert a.distance == pytest.approx(100 * math.hypot(x, y))
    assert a.angle == pytest.approx(math.degrees(math.atan2(-x, y)))


def test_a_movement_away_from_the_puck_fails(sim2):
    out = sim2.run_trial([-1.5, -3.0])
    assert not out.puck_moved and not out.success
    assert out.distance == 0.0


def test_wall_contact_stops_the_arm(sim2):
    out = sim2.run_trial([1.5707, 3.14])
    assert out.wall_contact and out.steps < 100


def test_thesis_variant_counts_wall_contacts_as_failures():
    lenient, strict = StrikerOneShot(2), StrikerOneShot(2, fail_on_wall=True)
    grid = [(a, b) for a in np.linspace(-1.57, 1.57, 8) for b in np.linspace(-3.14, 3.14, 8)]
    both = [(lenient.run_trial(p), strict.run_trial(p)) for p in grid]
    assert any(l.success and l.wall_contact for l, _ in both), "no trial both hit a wall and moved the puck"
    for l, s in both:
        assert s.success == (l.success and not l.wall_contact)


def test_puck_damping_changes_the_outcome():
    d = [0.17453293, -1.74532925]
    base = StrikerOneShot(2).run_trial(d)
    damped = StrikerOneShot(2, puck=PuckProperties(damping=1.0)).run_trial(d)
    assert damped.success and damped.distance < base.distance


@pytest.mark.parametrize(
    "displacement, match",
    [([0.1], "must have 2 values"), ([0.1, 0.2, 0.3], "must have 2 values"), ([2.0, 0.0], r"displacement\[0\]"),
     ([0.0, -3.5], r"displacement\[1\]"), ([np.nan, 0.0], "NaN")],
)
def test_bad_displacements_are_clear_errors(sim2, displacement, match):
    with pytest.raises(ValueError, match=match):
        sim2.run_trial(displacement)


def test_bad_configuration_is_a_clear_error():
    with pytest.raises(ValueError, match="n_links must be one of"):
        StrikerOneShot(3)
    with pytest.raises(ValueError, match="outcome must be one of"):
        StrikerOneShot(2, outcome="final")
    with pytest.raises(ValueError, match="PuckProperties.damping"):
        PuckProperties(damping=-1)


def test_simulator_errors_are_counted_not_raised(sim2, monkeypatch):
    def boom(*args, **kwargs):
        raise RuntimeError("solver exploded")

    monkeypatch.setattr(sim2, "_simulate", boom)
    out = sim2.run_trial([0.0, 0.0])
    assert not out.success and "solver exploded" in out.error
    assert sim2.sim_errors == 1


def test_gymnasium_env_runs_one_trial_per_episode():
    import thesislib.envs.gym_envs  # noqa: F401  (registers the ids)

    env = gym.make("thesislib/StrikerOneShot2Link-v0", render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (4,)
    obs, reward, terminated, truncated, info = env.step(np.array([0.17453293, -1.74532925]))
    assert terminated and not truncated and reward == 1.0 and info["outcome"].success
    frame = env.render()
    assert frame.shape[2] == 3 and frame.dtype == np.uint8 and frame.std() > 0
    assert gym.make("thesislib/StrikerOneShot5Link-v0").action_space.shape == (5,)


def test_render_is_an_rgb_array(sim2):
    img = render_striker(sim2, 160, 120)
    assert img.shape == (120, 160, 3)
