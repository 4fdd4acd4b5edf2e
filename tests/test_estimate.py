"""``--estimate``: a plan's cost from rates measured on this machine, cached by machine
(thesislib.qd.studies.estimate)."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from thesislib.cli import main
from thesislib.qd.studies import estimate
from thesislib.qd.studies.chapter4 import chapter4_plan, select4
from thesislib.qd.studies.estimate import calibrate
from thesislib.qd.studies.estimate import chapter4 as estimate4
from thesislib.qd.studies.estimate import chapter5 as estimate5


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("THESISLIB_CACHE", str(tmp_path))
    return tmp_path / "calibration.json"


@pytest.mark.slow
def test_the_calibration_is_measured_once_per_machine_and_then_read(cache, monkeypatch):
    monkeypatch.setattr(calibrate, "ROUND_SECONDS", 0.3)  # shorter rounds than a real calibration's
    first = estimate.calibration("kicker-mixed")
    assert first["evaluations_per_core_second"] > 0 and 0.5 < first["scaling_2"] < 2.5
    assert first["seconds_per_epoch_row"] > 0 and first["seconds_per_tz_point"] > 0
    assert 0 < estimate.mutation_seconds_per_child("kicker-mixed", 20) < 1.0  # PoMS's latent children
    stored = json.loads(cache.read_text())
    assert list(stored) == [estimate.machine_key()]

    def measured_again(*args):
        raise AssertionError("calibrated twice on one machine")

    monkeypatch.setattr(calibrate, "_rate", measured_again)
    monkeypatch.setattr(calibrate, "_scaling", measured_again)
    assert estimate.calibration("kicker-mixed") == first
    # another machine (here: another key) calibrates again
    monkeypatch.setattr(calibrate, "machine_key", lambda: "another machine")
    with pytest.raises(AssertionError, match="calibrated twice"):
        estimate.calibration("kicker-mixed")


def _fake_rates(monkeypatch, rate=100.0, scaling=1.8):
    def fake(name, measure):
        if name.startswith("rate/"):
            return rate
        if name.startswith("scaling/"):
            return scaling
        if name.startswith("mutation/"):
            return 1e-3
        return {"seconds_per_epoch_row": 1e-4, "seconds_per_tz_point": 1e-3}

    monkeypatch.setattr(calibrate, "_cached", fake)


def test_the_estimate_adds_evaluations_at_the_measured_rate_over_the_workers(monkeypatch):
    _fake_rates(monkeypatch)
    plan = select4(chapter4_plan("book"), ["large"])
    st = plan.study("large")
    one, two = (estimate.estimate_chapter4(plan, w, sizes={"large": 1200}) for w in (1, 2))
    assert one.rows[0]["evaluations"] == st.evaluations
    assert one.rows[0]["evaluation_seconds"] == pytest.approx(st.evaluations / 100.0)
    assert two.rows[0]["evaluation_seconds"] == pytest.approx(st.evaluations / 180.0)  # 2 x 0.9 efficiency
    trainings = len(st.studied) * st.seeds * len(st.models)
    per = st.budget.epochs * 0.7 * 1200 * 1e-4 + st.budget.grid_points ** 2 * 1e-3
    assert one.rows[0]["training_seconds"] == pytest.approx(trainings * per)
    assert two.rows[0]["training_seconds"] == pytest.approx(trainings * per / 2)
    assert "of evaluations, plus at most" in two.text() and f"{st.evaluations:,} evaluations" in two.text()


def test_chapter5_estimate_counts_every_run_of_the_plan(monkeypatch, capsys):
    _fake_rates(monkeypatch)
    from thesislib.qd.studies.chapter5 import chapter5_jobs, chapter5_plan

    plan = chapter5_plan("full")
    est = estimate.estimate_chapter5(plan, 16, dask=True)
    jobs = chapter5_jobs(plan)
    assert sum(r["runs"] for r in est.rows) == len(jobs)
    assert sum(r["evaluations"] for r in est.rows) == sum(c.n_init + c.batch_size * c.iterations_per_loop * n
                                                         for c, n in jobs)
    assert "16 Dask workers" in est.text()
    assert main(["chapter5", "--scale", "full", "--estimate", "--workers", "16", "--out", "unused"]) == 0
    assert "chapter 5 at full scale" in capsys.readouterr().out


def test_a_stop_size_study_is_estimated_from_the_committed_logs_to_that_size(monkeypatch):
    """Each collection costs the evaluations the committed logs take to hold the stop size (past their
    end: between the last fifth's rate and a power law fitted to the second half), rounded up to the
    study's checkpoints, never more than its budget."""
    _fake_rates(monkeypatch)
    st = chapter4_plan("book").study("thousand")
    per_loop = st.checkpoint_every * st.budget.batch_size
    evals = np.arange(1000, 41_001, 200.0)
    log = np.column_stack([evals, 50 * (evals / 1000) ** 0.5])  # grows as the square root: 316 at 40,000
    monkeypatch.setattr(estimate4, "_committed_logs4", lambda env: [log])
    low, high = estimate4._committed_evaluations4(st)
    assert (low - st.budget.n_init) % per_loop == 0 and (high - st.budget.n_init) % per_loop == 0
    assert high == 401_000  # the power law: 400,000, rounded up to a checkpoint...
    assert low < high / 1.5  # ... while the last fifth's rate, continued, gets there far sooner
    small = replace(st, stop_size=200)
    assert estimate4._committed_evaluations4(small) == (16_000, 16_000)  # inside the log: its first entry there
    # (200 at 16,000)
    assert estimate4._committed_evaluations4(replace(st, stop_size=2000))[1] == st.budget.evaluations  # the cap
    flat = np.array([[1000, 50], [11000, 50], [21000, 50]], float)
    monkeypatch.setattr(estimate4, "_committed_logs4", lambda env: [flat])
    assert estimate4._committed_evaluations4(st) == (st.budget.evaluations,) * 2  # never grows: the budget
    est = estimate.estimate_chapter4(select4(chapter4_plan("book"), ["thousand"]), 1)
    assert est.rows[0]["evaluations"] == st.collections * st.budget.evaluations
    assert "bounded by its budget" in est.text()


def test_chapter4_trains_each_model_at_its_own_calibrated_rate(monkeypatch):
    """An AE-CNN epoch costs several AE-FC epochs: each of a study's models is calibrated apart and the
    training time is the sum over them."""
    per_row = {"ae-fc": 1e-4, "ae-cnn": 6e-4, "vae": 1.2e-4, "ae-lipschitz": 1.5e-4}

    def fake(name, measure):
        if name.startswith("rate/"):
            return 100.0
        if name.startswith("scaling/"):
            return 2.0
        return {"seconds_per_epoch_row": per_row[name.split("/")[2]],
                "seconds_per_tz_point": per_row[name.split("/")[2]]}

    monkeypatch.setattr(calibrate, "_cached", fake)
    plan = select4(chapter4_plan("book"), ["large"])
    st = plan.study("large")
    est = estimate.estimate_chapter4(plan, 1, sizes={"large": 1000})
    expected = len(st.studied) * st.seeds * sum((st.budget.epochs * 0.7 * 1000 + st.budget.grid_points ** 2)
                                                * per_row[m] for m in st.models)
    assert set(st.models) == set(per_row)
    assert est.rows[0]["training_seconds"] == pytest.approx(expected)


def test_a_calibration_says_what_it_measures_once(cache, capsys):
    """The first call measures (and says so on stderr, naming the cache); the second reads the cache."""
    calls = []
    assert calibrate._cached("rate/example", lambda: calls.append(1) or 12.5) == 12.5
    assert "calibrating rate/example" in capsys.readouterr().err
    assert calibrate._cached("rate/example", lambda: calls.append(1) or 99.0) == 12.5
    assert calls == [1] and capsys.readouterr().err == ""


def _reaching(st, evals, at):
    """A log over ``evals`` that holds ``st``'s stop size from ``at`` evaluations on."""
    return np.column_stack([evals, np.where(evals >= at, st.stop_size, st.stop_size * evals / (2 * at))])


def test_a_stop_size_study_costs_the_mean_of_its_collections(monkeypatch):
    """The study costs the sum of its collections, so the per-collection figure is their mean (one slow
    collection moves it; the median would not)."""
    st = chapter4_plan("book").study("thousand")
    per_loop = st.checkpoint_every * st.budget.batch_size
    evals = np.arange(1000, 601_001, 5000.0)
    evals = np.arange(1000, 601_001, 1000.0)  # finer than the study's checkpoints (5,000 apart)
    fast, slow = _reaching(st, evals, 103_000), _reaching(st, evals, 411_000)  # 103,000 off a checkpoint
    monkeypatch.setattr(estimate4, "_committed_logs4", lambda env: [fast, fast, slow])
    low, high = estimate4._committed_evaluations4(st)
    at = lambda e: st.budget.n_init + per_loop * np.ceil((e - st.budget.n_init) / per_loop)  # noqa: E731
    assert (at(103_000), at(411_000)) == (106_000, 411_000)
    assert low == high == at((2 * at(103_000) + at(411_000)) / 3) == 211_000  # each rounded up; their mean, too


def test_a_collection_two_committed_studies_hold_is_read_once(monkeypatch, tmp_path):
    """A committed log that another committed log continues (the same collection in a shorter study, as
    ``large``'s 41,000 evaluations in ``thousand``), or repeats exactly, counts once, as the longer; a
    shorter log that differs from every longer one in any row is another collection and counts."""
    st = chapter4_plan("book").study("thousand")
    evals = np.arange(1000, 601_001, 5000.0)
    fast, slow = _reaching(st, evals, 101_000), _reaching(st, evals, 401_000)
    files = {"large.json": [slow[evals <= 41_000], fast[evals <= 41_000] + [0, 1]],
             "thousand.json": [slow, fast], "thousand-copy.json": [fast]}
    monkeypatch.setattr(estimate4.chapter4_files, "read_partial",
                        lambda path: ([{"env": "kicker-mixed", "log": log.tolist()} for log in files[path.name]], {},
                                      ["thousand/missing/seed-9"] if path.name == "thousand.json" else []))
    folder = tmp_path / "book" / "precomputed" / "chapter4"
    folder.mkdir(parents=True)
    for name in files:
        (folder / name).touch()
    monkeypatch.setattr(estimate4, "REPO_ROOT", tmp_path)
    got = estimate4._committed_logs4("kicker-mixed")
    assert len(got) == 3  # slow once; fast; and the short log that fast does not continue (one elite more)
    assert sum(np.array_equal(g, slow) for g in got) == 1 and sum(np.array_equal(g, fast) for g in got) == 1
    assert estimate4._committed_logs4("walker") == []


@pytest.mark.parametrize("shape", ["saturating", "plateau"])
def test_the_range_to_a_stop_size_is_ordered_and_a_log_that_stopped_growing_costs_the_budget(monkeypatch, shape):
    st = chapter4_plan("book").study("thousand")
    evals = np.arange(1000, 41_001, 200.0)
    sizes = 900 * (1 - np.exp(-evals / 8000)) + 10 if shape == "saturating" else np.minimum(evals / 40, 700)
    monkeypatch.setattr(estimate4, "_committed_logs4", lambda env: [np.column_stack([evals, sizes])] * 2)
    low, high = estimate4._committed_evaluations4(st)
    assert low <= high <= st.budget.evaluations
    if shape == "plateau":  # flat for its last half: its last fifth's rate never gets there
        assert high == st.budget.evaluations


def test_chapter5_retrainings_take_the_epochs_the_committed_runs_stopped_at():
    """Where committed runs of the same scale, method, task and training exist, a retraining is counted at
    the epochs their slope rule stopped at; otherwise at the cap."""
    book = estimate5._training_key(None, "book")
    recorded = [r["epochs"] for r in estimate5._committed_runs5()
                if (r["env"], r["method"], r["scale"], r["train"]) == ("kicker", "poms", "book", book) and r["epochs"]]
    if not recorded:
        pytest.skip("no committed book-scale PoMS runs on the Kicker")
    later = sorted(r[1] for r in recorded if len(r) > 1)
    assert estimate5._epochs5("kicker", "poms", 1, "book", book) == min(int(round(np.mean(later))), 300) < 300
    full = estimate5._training_key(None, "full")
    assert estimate5._epochs5("kicker", "poms", 1, "full", full) == 20_000  # no committed full-scale runs
    if not any(r["env"] == "striker2d" and r["method"] == "poms" and r["scale"] == "book"
               for r in estimate5._committed_runs5()):
        assert estimate5._epochs5("striker2d", "poms", 1, "book", book) == 300  # none committed: the cap


def test_chapter5_retrainings_take_the_epochs_of_runs_with_the_same_training(monkeypatch):
    """The epochs of a retraining come from runs of the same scale, method, task *and* training (the
    thesis' lr 1e-5 stops elsewhere than the book's 1e-3); past the last loop such a run reached (a
    pilot's), its last retraining's epochs; without any, the cap."""
    book, thesis = (1e-3, 300), (1e-5, 20_000)
    runs = ({"env": "kicker", "method": "poms", "scale": "book", "train": book, "epochs": [300, 101, 100],
             "log": [(500, 59)]},)
    pilot = ({"env": "kicker", "method": "poms", "scale": "book", "train": thesis, "epochs": [20_000, 125],
              "log": [(500, 59)]},)
    monkeypatch.setattr(estimate5, "_committed_runs5", lambda: runs)
    assert [estimate5._epochs5("kicker", "poms", k, "book", book) for k in range(4)] == [300, 101, 100, 100]
    assert estimate5._epochs5("kicker", "poms", 3, "book", thesis) == 20_000  # no run with that training: the cap
    assert [estimate5._epochs5("kicker", "poms", k, "book", thesis, pilot) for k in range(4)] == [20_000, 125, 125, 125]
    # the slope rule is erratic (issue 39's row (b)): the mean of the runs' epochs, which prices their sum
    erratic = pilot + ({"env": "kicker", "method": "poms", "scale": "book", "train": thesis,
                        "epochs": [20_000, 100, 1_000, 100], "log": [(500, 59)]},)
    assert [estimate5._epochs5("kicker", "poms", k, "book", thesis, erratic) for k in range(5)] == [
        20_000, 112, 1_000, 100, 331]  # loop 4: past every run, the mean of all retrainings from loop 1 on
    assert estimate5._training_key(None, "book") == book
    assert estimate5._training_key({"lr": 1e-5, "max_epochs": 20_000, "batch_size": 64}, "book") == thesis


def test_a_latent_methods_children_cost_their_mutation_at_the_counted_share(monkeypatch):
    """Latent children cost the calibrated mutation each, at the share of latent children that runs with
    counts (issue 39) show, else all children (a bound)."""
    log = [{"iteration": 0, "operators": {"initial": [10, 5, 0, 0]}},
           {"iteration": 1, "operators": {"latent": [150, 1, 0, 0], "parameter": [50, 3, 0, 0]}}]
    assert estimate5._share_of(log, "latent") == 0.75
    assert estimate5._share_of([{"iteration": 1}], "latent") is None  # a log made before the counts
    runs = ({"env": "kicker", "method": "poms", "variant": "", "latent_share": 0.75},
            {"env": "kicker", "method": "poms", "variant": "", "latent_share": None},
            {"env": "kicker", "method": "poms", "variant": "ucb", "latent_share": 0.2})
    monkeypatch.setattr(estimate5, "_committed_runs5", lambda: runs)
    assert estimate5._latent_share("kicker", "poms") == 0.75
    assert estimate5._latent_share("kicker", "poms", "ucb") == 0.2  # another mixing, another share
    assert estimate5._latent_share("kicker", "poms", "authors-bookkeeping") == 1.0  # none counted: the bound
    assert estimate5._latent_share("striker2d", "poms") == 1.0
    assert estimate5._variant_of("kicker", "poms", {"bookkeeping": "authors"}) == "authors-bookkeeping"


def test_chapter5_estimate_prices_a_stage_what_is_left_and_the_runs_made(monkeypatch):
    """``--loops`` prices every run stopped at that loop; with runs of the plan made so far (``--out``) the
    estimate also prices what is left (the plan less each made run's loops, capped at the stage) and sets
    each method's recorded time beside its price of the same loops; runs outside the plan are not counted."""
    _fake_rates(monkeypatch)
    from thesislib.qd.studies.chapter5 import chapter5_plan, select

    monkeypatch.setattr(estimate5, "_committed_runs5", lambda: ())
    plan = select(chapter5_plan("book", seeds=2), ["thesis-kicker"])
    st = plan.studies[0]
    per_loop = st.budget.batch_size * st.budget.iterations_per_loop
    whole, stage = estimate.estimate_chapter5(plan, 1), estimate.estimate_chapter5(plan, 1, loops=15)
    assert whole.left is None and not whole.check and "left to do" not in whole.text()
    assert whole.rows[0]["evaluations"] == st.runs * st.budget.evaluations
    assert stage.rows[0]["evaluations"] == st.runs * (st.budget.n_init + 15 * per_loop)
    assert stage.rows[0]["trainings"] == 2 * st.seeds * 16  # DDE and PoMS: after the initial batch and 15 loops
    assert "every run to loop 15" in stage.text()

    def made_run(seed, loops):
        return {"env": "kicker", "method": "mape-iso", "variant": "thesis-budget", "seed": seed, "loops": loops,
                "scale": "book", "train": estimate5._training_key(None, "book"), "epochs": [],
                "latent_share": None, "log": [(2000, 500)], "timing": {"rollouts": 2000.0, "other": 1000.0}}

    made = (made_run(0, 20), made_run(1, 10), made_run(7, 15))  # seed 0 past the stage; seed 7 not in the plan
    monkeypatch.setattr(estimate5, "_runs_made", lambda folder: made)
    est = estimate.estimate_chapter5(plan, 1, runs_folder="made", loops=15)
    done = ((st.budget.n_init + 15 * per_loop) + (st.budget.n_init + 10 * per_loop)) / 100.0  # at 100 per second
    assert est.left[0] == pytest.approx(est.rows[0]["evaluation_seconds"] - done)
    assert est.left[1] == pytest.approx(est.rows[0]["training_seconds"])  # MAPE-Iso trains no model
    made_time = ((st.budget.n_init + 20 * per_loop) + (st.budget.n_init + 10 * per_loop)) / 100.0  # all 20 loops
    assert est.check == [f"mape-iso (thesis-budget): 2 runs made, at loops 10 to 20: recorded 100 min, priced "
                         f"{estimate.report.hours(made_time)} on one core (x{6000 / made_time:.2f}); rollouts at "
                         f"{(st.budget.n_init + 10 * per_loop) / 2000:.0f} to "
                         f"{(st.budget.n_init + 20 * per_loop) / 2000:.0f} evaluations per second (calibrated: 100)"]
    assert "left to do: about" in est.text() and est.check[0] in est.text()


def test_chapter5_estimate_prices_a_study_run_as_callers_of_one_core(monkeypatch):
    """On N local cores the estimate also prices the study as N callers of ``--workers 1`` side by side: the
    runs' one-core seconds (evaluations, training, mutation) shared out over N, and what is left of them."""
    _fake_rates(monkeypatch)
    from thesislib.qd.studies.chapter5 import chapter5_plan, select

    monkeypatch.setattr(estimate5, "_committed_runs5", lambda: ())
    plan = select(chapter5_plan("book", seeds=2), ["thesis-kicker"])
    one, two = estimate.estimate_chapter5(plan, 1, loops=3), estimate.estimate_chapter5(plan, 2, loops=3)
    assert one.core_seconds == two.core_seconds and one.core_seconds[1] is None
    serial = sum(r["evaluation_seconds"] + r["training_seconds"] for r in one.rows)  # one worker: one core's time
    assert one.core_seconds[0] == pytest.approx(serial)
    assert "callers" not in one.text()
    assert f"or as 2 callers of --workers 1 side by side (a run each, its model fits on its own core): at least " \
           f"{estimate.report.hours(serial / 2)} (" in two.text()
    assert two.wall_seconds > serial / 2  # the process pool's way: evaluations spread, training serial
