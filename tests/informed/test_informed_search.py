import numpy as np
import pytest

from thesislib.envs import PuckProperties, StrikerOneShot
from thesislib.informed import (
    ParameterGrid,
    Penalisation,
    Search,
    SearchConfig,
    StoppingRule,
    assess_models,
    invert,
    select_next,
    transfer,
)
from thesislib.informed.grid import test_targets as targets_140
from thesislib.seeding import make_rng


@pytest.fixture(scope="module")
def sim2():
    return StrikerOneShot(2)


def test_grid_sizes_and_order():
    g = ParameterGrid.for_striker(2, 150)
    assert g.size == 22_500 and g.shape == (150, 150)
    np.testing.assert_allclose(g.points[0], [-np.pi / 2, -np.pi])
    np.testing.assert_allclose(g.points[1], [-np.pi / 2, -np.pi + 2 * np.pi / 149])  # last index fastest
    assert ParameterGrid.for_striker(5, 7).size == 16_807
    assert g.index_of(g.coords[1234]) == 1234


def test_the_140_test_targets_are_ordered_by_angle_first():
    t = targets_140()
    assert t.shape == (140, 2)
    np.testing.assert_array_equal(t[:7, 0], -65.0)
    np.testing.assert_array_equal(t[:7, 1], [5, 10, 15, 20, 25, 30, 35])
    np.testing.assert_array_equal(t[-1], [30.0, 35.0])
    assert len(np.unique(t[:, 0])) == 20


def test_pidf_by_hand_two_failures_and_one_success():
    grid = ParameterGrid([1.0, 1.0], 5)  # values -1, -0.5, 0, 0.5, 1 on both axes
    pidf = Penalisation(grid, cov=0.5, convention="thesis")
    f1, f2, s1 = grid.index_of((0, 0)), grid.index_of((0, 4)), grid.index_of((2, 2))
    pidf.update(f1, failed=True)  # counters: x0 value 0 -> 1, x1 value 0 -> 1; widths c = (1, 1)
    pidf.update(f2, failed=True)  # x0 value 0 -> 2, x1 value 4 -> 1; f = (2, 1), c = (1, 1.5)
    pidf.update(s1, failed=False)
    P = grid.points
    g1 = np.exp(-0.5 * ((P[:, 0] + 1) ** 2 / 0.5 + (P[:, 1] + 1) ** 2 / 0.5))
    g2 = np.exp(-0.5 * ((P[:, 0] + 1) ** 2 / 0.5 + (P[:, 1] - 1) ** 2 / 0.75))
    g3 = np.exp(-0.5 * (P[:, 0] ** 2 / 0.5 + P[:, 1] ** 2 / 0.5))
    np.testing.assert_allclose(pidf.density, np.clip(1 - g1 - g2 + g3, 0, 1), atol=1e-12)
    assert pidf.density[f1] < 0.1 and pidf.density[s1] == 1.0
    np.testing.assert_array_equal(pidf.counters[0], [2, 0, 0, 0, 0])  # the success at index 2 stays floored at 0
    assert pidf.counters[1].tolist() == [1, 0, 0, 0, 1]


def test_pidf_conventions_widen_opposite_parameters():
    grid = ParameterGrid([1.0, 1.0], 5)
    thesis, code = Penalisation(grid, convention="thesis"), Penalisation(grid, convention="code")
    for p in (thesis, code):
        p.update(grid.index_of((0, 0)), True)
        p.update(grid.index_of((0, 3)), True)  # parameter 0 repeats, parameter 1 does not
    assert thesis.widths()[0] < thesis.widths()[1]
    assert code.widths()[0] > code.widths()[1]


def test_select_next_never_revisits_and_breaks_ties_by_seed():
    scores = np.array([1.0, 1.0, 0.5, 1.0])
    explored = np.array([False, True, False, False])
    picks = {select_next(scores, explored, make_rng(s, "t")) for s in range(20)}
    assert picks == {0, 3}
    assert select_next(scores, np.ones(4, bool), make_rng(0, "t")) is None
    assert select_next(np.zeros(4), explored, make_rng(0, "t"), mode="sample") in (0, 2, 3)


def test_search_never_revisits_and_is_reproducible(sim2):
    grid = ParameterGrid.for_striker(2, 10)
    runs = [Search(sim2, grid, SearchConfig(method="informed", kernel="se", seed=3)) for _ in range(2)]
    for r in runs:
        r.run(60)
    a, b = ([rec.index for rec in r.records] for r in runs)
    assert a == b
    assert len(set(a)) == 60


def test_search_exhausts_a_small_grid_and_stops(sim2):
    grid = ParameterGrid.for_striker(2, 3)
    s = Search(sim2, grid, SearchConfig(seed=0))
    s.run(20)
    assert len(s.records) == 9 and s.stopped


def test_entropy_makes_the_same_choices_as_uidf(sim2):
    grid = ParameterGrid.for_striker(2, 10)
    seqs = []
    for method in ("uidf", "entropy"):
        s = Search(sim2, grid, SearchConfig(method=method, kernel="se", seed=1))
        s.run(30)
        seqs.append([r.index for r in s.records])
    assert seqs[0] == seqs[1]


def test_informed_finds_more_successes_than_random_on_10x10(sim2):
    grid = ParameterGrid.for_striker(2, 10)
    counts = {}
    for method in ("informed", "random"):
        s = Search(sim2, grid, SearchConfig(method=method, kernel="se", seed=0))
        s.run(50)
        counts[method] = s.n_success
    assert counts["informed"] > counts["random"]


def test_bo_variant_both_terms_act(sim2):
    grid = ParameterGrid.for_striker(2, 10)
    s = Search(sim2, grid, SearchConfig(method="bo", kernel="se", seed=0))
    s.run(15)
    both = s.scores()
    improve_only = s._decrease.mean[:, 0]
    assert np.ptp(both) > 0
    assert not np.allclose(np.argsort(both), np.argsort(improve_only)), "feasibility term changes the ranking"
    inert = Search(sim2, grid, SearchConfig(method="bo", kernel="se", seed=0, bo_feasibility="exact-half"))
    inert.run(15)
    mu_f = inert.uncertainty.mean[:, 0]
    assert not np.any(mu_f == 0.5), "the original feasibility test never fires"


def test_model_inversion_respects_the_penalty():
    angle = np.array([0.0, 10.0, 20.0, 30.0])
    dist = np.array([5.0, 10.0, 15.0, 20.0])
    assert invert(angle, dist, np.zeros(4), (20.0, 15.0)) == 2
    penalty = np.array([0.0, 0.0, 0.9, 0.0])
    assert invert(angle, dist, penalty, (20.0, 15.0)) in (1, 3)
    feasible = np.array([False, False, True, False])
    assert invert(angle, dist, penalty, (20.0, 15.0), feasible=feasible) == 2
    assert invert(angle, dist, np.ones(4) * 0.95, (20.0, 15.0)) == 2  # eps relaxed until something qualifies
    with pytest.raises(ValueError, match="delta"):
        invert(angle, dist, penalty, (0, 0), delta=2.0)


def test_evaluation_and_transfer_run(sim2):
    grid = ParameterGrid.for_striker(2, 20)
    s = Search(sim2, grid, SearchConfig(method="informed", kernel="rq", seed=0))
    s.run(40)
    targets = targets_140()[::10]
    res = assess_models(s, targets=targets)
    assert res.errors.shape == (14,) and res.failed.dtype == bool
    assert np.isfinite(res.mean_all)
    changed = StrikerOneShot(2, puck=PuckProperties(damping=0.3))
    tr = transfer(s, changed, targets=targets)
    assert tr.trials_rerun == s.n_success and 0 < tr.still_successful <= tr.trials_rerun


def test_stopping_rule():
    rule = StoppingRule(threshold=0.5, window=3, min_improvement=0.01)
    stops = [rule.update(u) for u in (1.0, 0.8, 0.6, 0.45, 0.449, 0.4489, 0.4488)]
    assert stops == [False] * 6 + [True]


def test_bad_configs_are_clear_errors(sim2):
    with pytest.raises(ValueError, match="method must be one of"):
        SearchConfig(method="greedy")
    with pytest.raises(ValueError, match="allowed kernels"):
        SearchConfig(kernel="laplace")
    with pytest.raises(ValueError, match="empty"):
        ParameterGrid([], 5)
    with pytest.raises(ValueError, match="resolution"):
        ParameterGrid([1.0], 1)
    with pytest.raises(ValueError, match="takes 2 parameters"):
        Search(sim2, ParameterGrid.for_striker(5, 3), SearchConfig())


def test_constant_guess_and_eval_points():
    from thesislib.informed import constant_guess_error
    from thesislib.informed.experiment import budget, eval_points

    # targets at 5 and 35 cm straight ahead: any point between them errs by 15 cm on average
    assert constant_guess_error(np.array([[0.0, 5.0], [0.0, 35.0]])) == pytest.approx(15.0, abs=1e-3)
    assert eval_points(30, 10, dense_until=3) == [1, 2, 3, 10, 20, 30]
    assert eval_points(25, 10, dense_until=0) == [10, 20, 25]
    assert budget("smoke").trials_2link < budget("book").trials_2link <= budget("full").trials_2link
    assert budget("full").res_2link == 150 and budget("full").trials_5link == 300


def test_first_useful_trial_reads_the_curve(sim2):
    from thesislib.informed.experiment import first_useful_trial, learning_curve

    grid = ParameterGrid.for_striker(2, 12)
    curve = learning_curve(sim2, grid, SearchConfig(kernel="se", seed=0), [5, 20], targets=targets_140()[::20])
    assert curve.trials.tolist() == [5, 20]
    assert first_useful_trial(curve, max_error=1e9, max_failed=10**6) == 5.0
    assert np.isnan(first_useful_trial(curve, max_error=-1.0))
    assert curve.at(19).trial == 5
