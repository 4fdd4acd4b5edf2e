import numpy as np
import pytest

from thesislib.envs.descriptors import GridDescriptor
from thesislib.qd import (
    ArchiveError,
    GridArchive,
    IsoEmitter,
    IsoLineEmitter,
    MapElites,
    average_fitness,
    correlation_spread,
    coverage_percent,
    neighbour_distance_map,
    parameter_correlation,
    qd_score,
)
from thesislib.qd.core.loop import EmptyStart
from thesislib.seeding import make_rng

GRID = GridDescriptor(("a", "b"), (0.0, 0.0), (1.0, 1.0), (5, 5))


def cell(i, j):
    return i * 5 + j


def _archive(cond, rng=None):
    arch = GridArchive(GRID, 2, cond, rng=rng or make_rng(0, "t"), env="toy")
    # neighbours of the centre cell (2, 2): both at parameter (0, 0)
    arch.add(np.zeros((2, 2)), [cell(1, 1), cell(3, 3)], np.zeros((2, 2)), [0.0, 0.0])
    arch.add([[1.0, 0.0]], [cell(2, 2)], [[0.5, 0.5]], [1.0])  # incumbent: distance 1 from them
    return arch


@pytest.mark.parametrize(
    "cond, params, fitness, replaced",
    [
        ("fitness", [5.0, 0.0], 2.0, True), ("fitness", [5.0, 0.0], 0.5, False),
        ("timing-first", [0.1, 0.0], 9.0, False), ("timing-last", [9.0, 9.0], -9.0, True),
        ("neighbour-similar", [0.5, 0.0], 0.0, True), ("neighbour-similar", [3.0, 0.0], 9.0, False),
        ("neighbour-different", [3.0, 0.0], -5.0, True), ("neighbour-different", [0.5, 0.0], 9.0, False),
        ("hybrid", [0.5, 0.0], 2.0, True), ("hybrid", [3.0, 0.0], 1.0, True), ("hybrid", [0.5, 0.0], 1.0, False),
    ],
)
def test_add_conditions_resolve_a_hand_made_conflict(cond, params, fitness, replaced):
    arch = _archive(cond)
    status = arch.add([params], [cell(2, 2)], [[0.5, 0.5]], [fitness])
    assert status[0] == (2 if replaced else 0)
    row = arch.elite_at(cell(2, 2))
    expected = params if replaced else [1.0, 0.0]
    np.testing.assert_array_equal(arch.params[row], expected)


def test_random_condition_is_a_seeded_coin_flip():
    outcomes = []
    for seed in range(40):
        arch = _archive("random", rng=make_rng(seed, "coin"))
        outcomes.append(int(arch.add([[7.0, 7.0]], [cell(2, 2)], [[0.5, 0.5]], [0.0])[0]))
    assert 10 < sum(o == 2 for o in outcomes) < 30
    again = _archive("random", rng=make_rng(3, "coin")).add([[7.0, 7.0]], [cell(2, 2)], [[0.5, 0.5]], [0.0])
    assert again[0] == outcomes[3]


def test_neighbours_are_two_rings_and_categorical_dimensions_must_match():
    arch = GridArchive(GRID, 1, "fitness")
    assert arch._offsets.shape == (24, 2)
    wall = GridDescriptor(("code", "y", "x"), (None, 0.0, 0.0), (None, 1.0, 1.0), (17, 30, 30))
    assert GridArchive(wall, 1)._offsets.shape == (24, 3)
    assert np.all(GridArchive(wall, 1)._offsets[:, 0] == 0)


def test_coverage_and_neighbour_distance_on_a_hand_made_archive():
    arch = GridArchive(GRID, 2, "fitness")
    arch.add([[0.0, 0.0], [3.0, 4.0], [6.0, 8.0]], [cell(0, 0), cell(0, 1), cell(4, 4)], np.zeros((3, 2)), [1, 2, 3])
    assert coverage_percent(arch) == 12.0 and arch.size == 3
    d = neighbour_distance_map(arch)
    assert d[cell(0, 0)] == pytest.approx(5.0) and d[cell(0, 1)] == pytest.approx(5.0)
    assert np.isnan(d[cell(4, 4)]) and np.isnan(d[cell(2, 2)])
    assert average_fitness(arch) == pytest.approx(2.0)
    assert qd_score(arch, r_min=0.0) == pytest.approx(6.0) and qd_score(arch, r_min=1.0) == pytest.approx(3.0)


def test_parameter_correlation_and_spread():
    arch = GridArchive(GRID, 3, "fitness")
    x = np.linspace(0, 1, 10)
    arch.add(np.stack([x, 2 * x + 1, -x], axis=1), np.arange(10), np.zeros((10, 2)), np.zeros(10))
    corr = parameter_correlation(arch)
    np.testing.assert_allclose(corr, [[1, 1, -1], [1, 1, -1], [-1, -1, 1]], atol=1e-12)
    assert correlation_spread(corr) == pytest.approx(np.std([1, -1, 1, -1, -1, -1]))


def test_snapshot_round_trip_and_mismatch_errors(tmp_path):
    arch = _archive("neighbour-different")
    arch.add([[4.0, 4.0]], [cell(0, 4)], [[0.1, 0.9]], [3.0], iteration=7, parents=[2])
    path = arch.save(tmp_path / "a.npz")
    back = GridArchive.load(path, descriptor=GRID, env="toy")
    for k, v in arch.elites().items():
        np.testing.assert_array_equal(back.elites()[k], v)
    assert back.add_condition == "neighbour-different" and back.elite_at(cell(0, 4)) == arch.elite_at(cell(0, 4))
    with pytest.raises(ArchiveError, match="environment 'toy', not 'kicker'"):
        GridArchive.load(path, env="kicker")
    with pytest.raises(ArchiveError, match="behaviour grid"):
        GridArchive.load(path, descriptor=GridDescriptor(("a",), (0.0,), (1.0,), (7,)))


def test_bad_names_are_clear_errors():
    with pytest.raises(ValueError, match="allowed: fitness, random"):
        GridArchive(GRID, 2, "elitist")
    with pytest.raises(ValueError, match="empty"):
        IsoEmitter().ask(GridArchive(GRID, 2), 3, make_rng(0, "e"))


def test_emitters_and_a_short_map_elites_run_are_reproducible():
    runs = []
    for _ in range(2):
        me = MapElites("striker2d", IsoLineEmitter(), "random", batch_size=8, n_init=16, seed=4)
        me.run(2)
        runs.append(me.archive.elites())
    for k in runs[0]:
        np.testing.assert_array_equal(runs[0][k], runs[1][k])
    assert me.evaluations == 32 and me.log[-1].iteration == 2
    assert np.all(me.archive.iteration <= 2)


def test_the_archive_shows_its_filled_cells_only():
    a = GridArchive(GRID, 2)
    status = a.add(np.ones((3, 2)), [0, 5, 0], np.zeros((3, 2)), [1.0, 2.0, 3.0])
    assert status.tolist() == [1, 1, 2] and a.size == 2
    assert a.params.shape == (2, 2) and a.cells.tolist() == [0, 5] and a.fitness.tolist() == [3.0, 2.0]
    assert all(len(v) == 2 for v in a.elites().values())


def test_ucb1_tries_each_arm_then_exploits():
    from thesislib.qd.core.bandit import UCB1

    b = UCB1(3)
    rewards = {0: 0.1, 1: 0.9, 2: 0.2}
    pulls = []
    for _ in range(40):
        arm = b.select()
        pulls.append(arm)
        b.update(arm, rewards[arm])
    assert set(pulls[:3]) == {0, 1, 2}  # no arm is left untried
    assert pulls[-10:].count(1) >= 8  # and the best one dominates
    state = b.state_dict()
    again = UCB1(3)
    again.load_state_dict(state)
    assert again.select() == b.select()
    with pytest.raises(ValueError, match="bandit state has 3 arms, this bandit 4"):
        UCB1(4).load_state_dict(state)
    with pytest.raises(ValueError, match="n_arms must be a positive integer"):
        UCB1(0)


def test_a_readers_own_emitter_plugs_into_the_loop():
    """Any object with ask / tell (an Emitter subclass) drives MapElites; tell gets the archive's status."""
    from thesislib.qd import Emitter

    class Crossover(Emitter):
        name = "uniform-crossover"

        def __init__(self):
            self.told = []

        def ask(self, archive, n, rng):
            a, b = (rng.choice(archive.size, n) for _ in range(2))
            mask = rng.random((n, archive.n_params)) < 0.5
            return np.where(mask, archive.params[a], archive.params[b]), archive.ids[a].copy()

        def tell(self, status):
            self.told.append(status.copy())

    em = Crossover()
    me = MapElites("striker2d", em, "fitness", batch_size=8, n_init=16, seed=1)
    log = me.run(3)
    assert len(em.told) == 3 and all(s.shape == (8,) and set(s) <= {0, 1, 2} for s in em.told)
    assert [e.added + e.replaced for e in log[1:]] == [int((s > 0).sum()) for s in em.told]
    assert me.name == "uniform-crossover" and np.isnan(log[-1].mixing_ratio)


def test_an_initial_batch_that_fills_no_cell_stops_the_search_once_and_clearly():
    """One initialisation path (issue 42): the initial batch is evaluated once, whatever it gave; if every
    initial policy failed, asking for offspring is an EmptyStart error, never a second initial batch."""
    class AllFail(MapElites):
        def initialise(self):  # every initial policy has a NaN parameter: each evaluation fails, counted
            return self._evaluate_and_add(np.full((self.n_init, self.info.policy.n_params), np.nan), None, 0.0)[0]

    me = AllFail("striker2d", IsoEmitter(0.1), "fitness", batch_size=8, n_init=16, seed=1)
    for attempt in range(2):
        with pytest.raises(EmptyStart, match="every one of the 16 initial policies failed on striker2d"):
            me.run(1)
        assert len(me.log) == 1 and me.log[0].failed == 16 and me.log[0].size == 0 and me.evaluations == 16
    with pytest.raises(EmptyStart):
        me.run_loops(1)
    assert len(me.log) == 1


def test_the_core_loop_holds_no_configuration_and_takes_its_settings_by_keyword():
    import inspect

    params = inspect.signature(MapElites).parameters
    positional = [n for n, p in params.items() if p.kind is p.POSITIONAL_OR_KEYWORD]
    assert positional == ["env", "emitter", "add_condition"]
    with pytest.raises(TypeError):
        MapElites("striker2d", IsoEmitter(0.1), "fitness", 8)
    me = MapElites("striker2d", IsoEmitter(0.1), batch_size=8, n_init=16, seed=1)
    assert not hasattr(me, "config") and me.name == "iso" and me.engine == "compiled"
