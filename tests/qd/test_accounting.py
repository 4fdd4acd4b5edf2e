"""Operator accounting (issue 39) and the diagnosis' bookkeeping variants: the counts add up, cost no
random draw, survive a checkpoint, and the variants do what their documentation says."""

import json

import numpy as np
import pytest

from thesislib.evaluation import evaluate
from thesislib.manifold import TrainConfig
from thesislib.policies import init_uniform
from thesislib.qd import MapElites, RunConfig, make_run, run_loops
from thesislib.qd.core.accounting import COUNTS, count_by_kind, loop_rates, per_loop
from thesislib.qd.core.archive import AddStatus
from thesislib.qd.core.emitters import IsoEmitter
from thesislib.qd.core.loop import initial_population_rng
from thesislib.qd.io.checkpoints import resume
from thesislib.qd.io.runs import run_name, summarise
from thesislib.qd.methods.registry import METHOD_NAMES
from thesislib.qd.studies.chapter5 import (
    DIAGNOSE_STUDIES,
    THESIS_KICKER_STUDIES,
    chapter5_jobs,
    chapter5_plan,
    search_budget,
    select,
    thesis_kicker_budget,
    thesis_training,
)

TINY = dict(env="striker2d", n_init=24, batch_size=8, iterations_per_loop=2,
            train=TrainConfig(lr=1e-3, max_epochs=5, min_epochs=2, window=2))
MODEL = dict(latent=4, hidden=16)
KINDS = {"poms": {"latent", "parameter"}, "poms-pinv": {"latent", "parameter"}, "poms-pca": {"latent", "parameter"},
         "poms-no-jacobian": {"latent", "parameter"}, "dde": {"crossover", "iso-line", "iso"},
         "mape-iso": {"iso"}, "mape-isolinedd": {"iso-line"}, "ps-uniform": {"random"}, "ps-glorot": {"random"}}


def _config(method, **kw):
    model = MODEL if method in ("poms", "poms-pinv", "poms-pca", "poms-no-jacobian", "dde") else {}
    return RunConfig(**TINY, **model, method=method, **kw)


def _check_sums(run):
    previous = 0
    for e in run.log:
        made = sum(c[0] for c in e.operators.values())
        assert made == (run.n_init if e.iteration == 0 else run.batch_size)
        assert sum(c[1] for c in e.operators.values()) == e.size - previous == e.added
        assert sum(c[2] for c in e.operators.values()) == e.replaced
        assert sum(c[3] for c in e.operators.values()) == e.failed
        previous = e.size


@pytest.mark.parametrize("method", METHOD_NAMES)
def test_every_method_counts_each_kind_and_the_counts_add_up(method):
    run = make_run(_config(method, seed=2)).run_loops(2)
    assert set(KINDS) == set(METHOD_NAMES)
    assert set(run.log[0].operators) == {"initial"}
    assert all(set(e.operators) == KINDS[method] for e in run.log[1:])
    _check_sums(run)
    if method in ("poms", "poms-pinv", "poms-pca"):  # the parameter-space share is the logged mixing ratio
        for e in run.log[1:]:
            assert e.operators["parameter"][0] / run.batch_size == pytest.approx(e.mixing_ratio)


class _HalfBroken(IsoEmitter):
    """Iso children, every other one made NaN (a policy whose evaluation fails), as a second kind."""

    kind_names = ("iso", "broken")

    def ask(self, archive, n, rng):
        children, parents = super().ask(archive, n, rng)
        children[1::2] = np.nan
        return children, parents

    def child_kinds(self, n):
        return (np.arange(n) % 2).astype(np.int64)


def test_failed_evaluations_are_counted_with_their_kind():
    run = MapElites("striker2d", _HalfBroken(0.1), "fitness", batch_size=8, n_init=16, seed=0)
    run.run(3)
    for e in run.log[1:]:
        assert e.operators["broken"] == [4, 0, 0, 4] and e.operators["iso"][3] == 0
    _check_sums(run)


def test_count_by_kind_rejects_what_does_not_fit():
    status = np.array([AddStatus.NEW, AddStatus.REPLACED, AddStatus.NOT_ADDED], dtype=np.int8)
    assert count_by_kind(("a", "b"), np.array([0, 1, 1]), status, np.array([1, 1, 0], bool)) == \
        {"a": [1, 1, 0, 0], "b": [2, 0, 1, 1]}
    with pytest.raises(ValueError, match="kinds must index the 2 kind names"):
        count_by_kind(("a", "b"), np.array([0, 2, 1]), status, np.ones(3, bool))
    with pytest.raises(ValueError, match="one entry per child"):
        count_by_kind(("a",), np.zeros(2, int), status, np.ones(3, bool))


def test_counts_survive_a_checkpoint_and_old_logs_read_as_unknown(tmp_path):
    cfg = _config("dde", seed=1)
    whole = make_run(cfg).run_loops(2)
    run_loops(make_run(cfg), 1, tmp_path)
    resumed = run_loops(resume(tmp_path, expect=cfg), 2, tmp_path)
    assert [e.operators for e in resumed.log] == [e.operators for e in whole.log]
    rates = loop_rates([e.to_dict() for e in whole.log])
    assert [r["loop"] for r in rates] == [0, 1]
    for r in rates:
        assert sum(k["made"] for k in r["kinds"].values()) == 2 * 8
        assert sum(k["share"] for k in r["kinds"].values()) == pytest.approx(1.0)
        assert all(set(COUNTS) <= set(k) for k in r["kinds"].values())
    state = json.loads((tmp_path / "state.json").read_text())  # a checkpoint written before the counts
    for e in state["log"]:
        del e["operators"]
    (tmp_path / "state.json").write_text(json.dumps(state))
    old = resume(tmp_path)
    assert all(e.operators is None for e in old.log)
    assert loop_rates([e.to_dict() for e in old.log]) is None  # unknown, not zero
    assert loop_rates([{k: v for k, v in e.to_dict().items() if k != "operators"} for e in whole.log]) is None


def test_a_log_at_loop_resolution_keeps_the_loops_counts_and_the_archive_at_their_ends():
    """Issue 41's files: one row per loop, the same loop rates, events summed, the state of the loop's end."""
    run = make_run(RunConfig(**dict(TINY, iterations_per_loop=3), **MODEL, method="poms", seed=2)).run_loops(3)
    log = [e.to_dict() for e in run.log]
    thin = per_loop(log)
    assert [(e["loop"], e["iteration"]) for e in thin] == [(0, 0), (0, 3), (1, 6), (2, 9)]
    assert thin[0] == log[0] and thin[-1]["evaluations"] == log[-1]["evaluations"]
    for row in thin[1:]:
        rows = [e for e in log if e["loop"] == row["loop"] and e["iteration"] > 0]
        assert {k: row[k] for k in ("size", "coverage", "fitness_sum", "fitness_min")} == \
            {k: rows[-1][k] for k in ("size", "coverage", "fitness_sum", "fitness_min")}
        assert row["added"] == sum(e["added"] for e in rows) and row["failed"] == sum(e["failed"] for e in rows)
        assert row["mixing_ratio"] == pytest.approx(np.mean([e["mixing_ratio"] for e in rows]))
    assert sum(e["added"] for e in thin) == thin[-1]["size"] == len(run.archive.cells)  # new cells: the growth
    assert loop_rates(thin) == loop_rates(log) and per_loop(thin) == thin
    unknown = [dict(e, operators=None) for e in log]
    assert all(e["operators"] is None for e in per_loop(unknown)) and loop_rates(per_loop(unknown)) is None


def test_the_authors_bookkeeping_keeps_first_policies_and_trains_on_its_dataset():
    authors = make_run(_config("poms", seed=4, bookkeeping="authors"))
    assert authors.config.held_out == "found" and authors.emitter.power == 1
    assert make_run(_config("poms", seed=4)).emitter.power == 2  # squared errors against their mean
    authors.initialise()
    # the initial archive: each cell's first policy (the authors' code builds it from its dataset)
    params = init_uniform(authors.info.policy, authors.n_init, initial_population_rng(4, "striker2d", "uniform"))
    first = {}
    for i, cell in enumerate(evaluate("striker2d", params).cells):
        if cell >= 0:
            first.setdefault(int(cell), i)
    assert len(first) < authors.n_init  # some cells were hit twice
    for cell, i in first.items():
        np.testing.assert_array_equal(authors.archive.params[authors.archive.elite_at(cell)], params[i])
    r = authors.retraining
    np.testing.assert_array_equal(r.dataset, authors.archive.params)  # loop 0 trained on the initial archive
    size0 = authors.archive.size
    authors.run_loop()
    # the next fit added the cells found in the loop, each as its elite stood at the end of the loop
    assert r.dataset.shape[0] == authors.archive.size
    np.testing.assert_array_equal(r.dataset[size0:], authors.archive.params[size0:])
    X, order = r.training_set(authors.archive)
    assert order is None and X is r.dataset
    for _ in range(authors.iterations_per_loop):
        authors.step()
    assert r.dataset.shape[0] < authors.archive.size  # cells found since the last fit wait for the next one
    book = make_run(_config("poms", seed=4))
    book.initialise()
    assert book.archive.size == authors.log[0].size  # the same cells, but coin flips chose among duplicates
    assert not np.array_equal(book.archive.params, authors.archive.params[: book.archive.size])


def test_latent_children_are_stored_with_error_zero_and_errors_are_never_refreshed():
    run = make_run(_config("poms", seed=5, bookkeeping="authors", mixing="fixed"))
    run.initialise()
    entered_latent = 0
    for _ in range(run.iterations_per_loop):
        run.step()
        assert run.emitter.decoded(run.batch_size).sum() == run.batch_size - run.batch_size // 2  # half latent
        entered_latent += sum(run.log[-1].operators["latent"][1:3])
    errors = run.retraining.errors[: run.archive.size].copy()
    zeros = int((errors == 0).sum())
    assert entered_latent > 0 and 0 < zeros <= entered_latent
    run.retraining.fit(run.archive, 1)  # a retraining refreshes no stored error (the authors' code)
    np.testing.assert_array_equal(run.retraining.errors[: run.archive.size], errors)
    assert run.retraining.history[-1]["relative_error_median"] > 0  # the history still measures every elite
    book = make_run(_config("poms", seed=5, mixing="fixed"))
    book.run(book.iterations_per_loop)
    assert np.all(book.retraining.errors[: book.archive.size] > 0)
    before = book.retraining.errors.copy()
    book.retraining.fit(book.archive, 1)
    assert not np.array_equal(book.retraining.errors, before)  # the book's bookkeeping recomputes them


def test_the_held_out_set_of_the_cells_found_first():
    cfg = _config("poms", seed=6, held_out="found")
    run = make_run(cfg)
    run.initialise()
    for _ in range(3):
        run.step()
    X, order = run.retraining.training_set(run.archive)
    assert order is None and np.array_equal(X, run.archive.params)  # rows: the order the cells were found
    X, order = make_run(_config("poms", seed=6)).retraining.training_set(run.archive)
    np.testing.assert_array_equal(order, run.archive.ids)  # the default: ids, renewed by every replacement
    assert run.archive.ids.tolist() != sorted(run.archive.ids.tolist())  # so the two orders differ here


def test_an_authors_bookkeeping_run_resumes_exactly(tmp_path):
    cfg = _config("poms", seed=7, bookkeeping="authors")
    whole = make_run(cfg).run_loops(2)
    run_loops(make_run(cfg), 1, tmp_path)
    assert (tmp_path / "loop-0001-retraining.npz").exists()
    resumed = run_loops(resume(tmp_path, expect=cfg), 2, tmp_path)
    np.testing.assert_array_equal(resumed.retraining.dataset, whole.retraining.dataset)
    for k, v in whole.archive.elites().items():
        np.testing.assert_array_equal(resumed.archive.elites()[k], v)
    np.testing.assert_array_equal(resumed.retraining.errors, whole.retraining.errors)
    assert not (tmp_path / "loop-0001-retraining.npz").exists() and (tmp_path / "loop-0002-retraining.npz").exists()
    (tmp_path / "loop-0002-retraining.npz").unlink()
    with pytest.raises(ValueError, match="loop-0002-retraining.npz is missing"):
        resume(tmp_path)


def test_the_variants_are_checked_and_named():
    with pytest.raises(ValueError, match="mape-iso has no manifold model, so bookkeeping must be left unset"):
        RunConfig(method="mape-iso", bookkeeping="authors")
    with pytest.raises(ValueError, match="bookkeeping must be one of book, authors; got 'thesis'"):
        RunConfig(bookkeeping="thesis")
    with pytest.raises(ValueError, match="held_out must be found"):
        RunConfig(bookkeeping="authors", held_out="replaced")
    with pytest.raises(ValueError, match="held_out must be one of replaced, found"):
        RunConfig(held_out="oldest")
    with pytest.raises(ValueError, match="label must be a string of letters"):
        RunConfig(label="thesis shape")
    assert run_name(RunConfig(bookkeeping="authors")) == "kicker/poms-authors-bookkeeping/seed-0"
    assert run_name(RunConfig(held_out="found")) == "kicker/poms-held-out-found/seed-0"
    assert run_name(RunConfig(method="mape-iso", label="thesis-shape")) == "kicker/mape-iso-thesis-shape/seed-0"
    assert run_name(RunConfig()) == "kicker/poms/seed-0"  # the defaults name no variant (older folders stay valid)


@pytest.mark.parametrize("scale", ["smoke", "book"])
def test_the_diagnosis_is_run_only_when_named(scale):
    plan = chapter5_plan(scale)
    assert not any(s.name.startswith("diagnose") for s in plan.studies)
    assert [s.name for s in plan.on_demand] == list(DIAGNOSE_STUDIES) + list(THESIS_KICKER_STUDIES)
    diag = select(plan, list(DIAGNOSE_STUDIES))
    jobs = chapter5_jobs(diag)
    core = select(plan, ["core-kicker"], 5).core.budget
    for st in diag.studies:
        assert st.envs == ("kicker",) and st.seeds == core.seeds
        assert st.budget.evaluations >= core.evaluations
        assert st.budget.evaluations - core.evaluations < st.budget.batch_size * st.budget.iterations_per_loop
    shape = diag.study("diagnose-shape")
    assert shape.methods == ("poms", "mape-iso") and shape.budget.n_init > core.n_init
    assert shape.budget.iterations_per_loop == 2 * core.iterations_per_loop
    assert {c.train for c, _ in jobs if c.label == "thesis-training"} == {thesis_training(scale)}
    assert len({run_name(c) for c, _ in jobs}) == len(jobs) == 7 * core.seeds  # rows (a), (d), (c) PoMS and MAPE-Iso,
    # (b), (e), the control
    if scale == "book":
        assert shape.budget.n_init == 2000 and core.evaluations == 100_500 and shape.budget.evaluations == 102_000
        assert thesis_training(scale) == TrainConfig(lr=1e-5, max_epochs=20_000)


@pytest.mark.parametrize("scale", ["smoke", "book"])
def test_the_thesis_budget_on_the_kicker_runs_the_thesis_poms_beside_the_books(scale):
    """Issue 41's plan: every method of a seed from one initial population at the thesis' loop shape;
    PoMS as the thesis ran it (the authors' bookkeeping, the thesis' training) in the main study, the
    book's PoMS and PoMS-pinv beside it at the same budget."""
    plan = select(chapter5_plan(scale), list(THESIS_KICKER_STUDIES))
    jobs = chapter5_jobs(plan)
    budget = plan.study("thesis-kicker").budget
    assert budget == thesis_kicker_budget(scale, seeds=search_budget(scale).seeds)
    assert len({run_name(c) for c, _ in jobs}) == len(jobs) == 5 * budget.seeds
    assert {(c.n_init, c.batch_size, c.iterations_per_loop, n) for c, n in jobs} == \
        {(budget.n_init, budget.batch_size, budget.iterations_per_loop, budget.loops)}
    main_ = {(c.method, c.bookkeeping, c.train.lr) for c, _ in chapter5_jobs(select(plan, ["thesis-kicker"]))
             if c.method != "mape-iso"}
    assert main_ == {("poms", "authors", thesis_training(scale).lr), ("dde", "book", search_budget(scale).lr)}
    book = {(c.method, c.bookkeeping, c.train) for c, _ in chapter5_jobs(select(plan, ["thesis-kicker-book"]))}
    assert {m for m, *_ in book} == {"poms", "poms-pinv"} and {b for _, b, _ in book} == {"book"}
    assert {t.lr for *_, t in book} == {search_budget(scale).lr}
    assert {c.seed for c, _ in jobs} == set(range(budget.seeds))
    if scale == "book":
        assert budget.evaluations == 1_002_000 and budget.iterations_per_loop * budget.batch_size == 20_000
        assert "kicker/poms-authors-bookkeeping-thesis-budget/seed-4" in {run_name(c) for c, _ in jobs}


def test_summaries_carry_their_training():
    run = make_run(_config("poms", seed=0)).run_loops(1)
    assert summarise(run)["train"]["lr"] == 1e-3
    assert summarise(make_run(_config("mape-iso", seed=0)).run_loops(1))["train"] is None


def test_the_diagnosis_rows_pair_by_seed_and_keep_the_books_question_apart():
    from thesislib import claims
    from thesislib.qd.studies.diagnosis_report import diagnosis_groups, diagnosis_rows, kind_rates, thesis_reading

    def fake(method, variant, seed, coverage):
        return {"env": "kicker", "method": method, "variant": variant, "seed": seed,
                "log": [{"evaluations": 100, "coverage": 0.0, "iteration": 0},
                        {"evaluations": 100_500, "coverage": coverage, "iteration": 1},
                        {"evaluations": 102_000, "coverage": 1.0, "iteration": 2}]}
    core = [fake("poms", "", s, 0.20 + 0.01 * s) for s in range(5)] + [fake("mape-iso", "", s, 0.30) for s in range(5)]
    diag = ([fake("poms", "authors-bookkeeping", s, 0.25 + 0.01 * s) for s in range(5)]
            + [fake("poms", "thesis-shape", s, 0.10) for s in range(5)]
            + [fake("mape-iso", "thesis-shape", s, 0.05) for s in range(5)])
    groups = diagnosis_groups(diag, core)
    assert list(groups) == ["book PoMS (kicker-5x.json)", "book MAPE-Iso (kicker-5x.json)", "(a) authors' bookkeeping",
                            "(c) thesis' loop shape", "(c) MAPE-Iso, thesis' loop shape"]
    table = claims.ClaimsTable("ch5_test")
    out = diagnosis_rows(table, groups, 100_500)  # read at 100,500: the shape runs' later 100 % is not used
    assert out["(a) authors' bookkeeping"]["verdict_vs_poms"] == "holds"  # above the book's PoMS in 5 of 5 seeds
    assert out["(a) authors' bookkeeping"]["verdict_vs_iso"] == "contradicted"
    assert out["(c) thesis' loop shape"]["verdict_vs_iso"] == "holds"  # against MAPE-Iso of its own shape
    assert out["(c) thesis' loop shape"]["median_iso"] == 5.0
    assert [c.kind for c in table.claims] == ["thesis", "self-check"] * 2 and all(c.precomputed for c in table.claims)
    assert kind_rates(core) is None and thesis_reading(core) is None  # no counts: unknown


def test_first_loop_reads_the_initial_training_set_and_the_shares_of_two_loops():
    from thesislib.qd.studies.diagnosis_report import first_loop

    run = make_run(_config("poms", seed=1)).run_loops(2)
    s = summarise(run)
    f = first_loop([s])
    initial = run.log[0].operators["initial"][1]
    assert f["initial"] == initial and f["grown"] == max(e.size for e in run.log if e.loop == 0)
    first = [e.operators for e in run.log if e.loop == 0 and e.iteration > 0]
    assert f["parameter_first"] == pytest.approx(sum(o["parameter"][0] for o in first)
                                                 / sum(sum(c[0] for c in o.values()) for o in first))
    assert 0 <= f["parameter_next"] <= 1
    assert first_loop([dict(s, log=[dict(e, operators=None) for e in s["log"]])]) is None  # made before the counts
