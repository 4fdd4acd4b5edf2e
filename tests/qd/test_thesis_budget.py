"""The thesis-budget study's report (thesislib.qd.studies.thesis_budget): pairing by seed, coverage at
the marks, what a file holds against its plan, and its figure."""

import matplotlib.pyplot as plt
import pytest

import thesislib  # noqa: F401  (the numeric pins before numpy's first use)
from thesislib.plotting import apply_style, title_overlaps
from thesislib.qd.studies.thesis_budget import (
    at_common_budget,
    budget_status,
    coverage_at,
    marks_rows,
    paired_by_seed,
    reading_text,
    thesis_budget_figure,
)


def _run(method, seed, coverages, size0=10, sum0=-5.0, initial_add=None, start=2000, step=20_000):
    """A summary with a per-loop log: the initial archive at ``start``, then one entry per loop."""
    log = [{"evaluations": start + i * step, "coverage": c, "size": size0 + 100 * i, "fitness_sum": sum0 - i,
            "fitness_mean": -1.0 - 0.01 * i, "fitness_min": -3.0} for i, c in enumerate(coverages)]
    run = {"method": method, "env": "kicker", "seed": seed, "variant": "", "log": log}
    if initial_add is not None:
        run["initial_add"] = initial_add
    return run


def test_runs_pair_by_seed_when_each_seed_starts_from_one_population():
    a, b = _run("mape-iso", 0, [0.1]), _run("dde", 0, [0.1])
    assert paired_by_seed([a, b, _run("mape-iso", 1, [0.1], size0=12), _run("dde", 1, [0.1], size0=12)])
    assert not paired_by_seed([a, _run("dde", 0, [0.1], size0=11)])  # other cells: another population
    assert not paired_by_seed([a, _run("dde", 0, [0.1], sum0=-6.0)])  # same rule, other elites
    # the authors' bookkeeping keeps each cell's first policy of the same population: same cells, other elites
    first = _run("poms", 0, [0.1], sum0=-4.0, initial_add="timing-first")
    assert paired_by_seed([dict(a, initial_add="random"), dict(b, initial_add="random"), first])
    assert not paired_by_seed([dict(a, initial_add="random"), dict(first, log=[dict(first["log"][0], size=9)])])


def test_coverage_is_read_at_the_first_logged_count_at_or_past_a_mark():
    rs = [_run("poms", s, [0.01, 0.05, 0.10, 0.20]) for s in range(3)]  # 2,000 22,000 42,000 62,000
    values, at = coverage_at(rs, 40_000)
    assert at == 42_000 and values == pytest.approx([10.0] * 3)
    assert coverage_at(rs, 62_000)[1] == 62_000
    assert coverage_at(rs, 62_001) == ([], None)  # past the last entry: not reached
    short = rs + [_run("poms", 3, [0.01, 0.05])]
    assert coverage_at(short, 40_000) == ([], None)  # one run short: no median at that mark


def test_marks_rows_and_the_reading_say_where_runs_stop():
    sources = {"thesis": {"poms": [_run("poms", s, [0.0, 0.2, 0.4]) for s in range(2)],
                          "mape-iso": [_run("mape-iso", s, [0.0, 0.3, 0.35]) for s in range(2)]},
               "small": {"poms": [_run("poms", 0, [0.0, 0.1], start=500, step=20_000)], "dde": [],
                         "mape-iso": [_run("mape-iso", 0, [0.0, 0.1], start=500, step=5_000)]}}  # to 5,500: no row
    rows = marks_rows(sources, marks=(20_000, 40_000))
    assert [r[:3] for r in rows] == [("thesis", "PoMS", 2), ("thesis", "MAPE-Iso", 2), ("small", "PoMS", 1)]
    assert rows[0][3].startswith("20.0 %") and rows[0][3].endswith("at 22,000")
    assert rows[2][4] == "—"  # the small run stops at 20,500
    text = reading_text(sources["thesis"], marks=(20_000, 40_000))
    assert text == ("at 22,000 evaluations MAPE-Iso 30.0 %, PoMS 20.0 %; "
                    "at 42,000 evaluations PoMS 40.0 %, MAPE-Iso 35.0 %")


def test_budget_status_names_what_is_missing_and_how_far_the_runs_are():
    by = {"mape-iso": [_run("mape-iso", s, [0.0] * 16) for s in range(5)],
          "dde": [_run("dde", s, [0.0] * 16) for s in range(3)]}
    status = budget_status(by, ["mape-iso", "dde", "poms"], 5, 1_002_000)
    assert status["missing"] == ["dde", "poms"] and not status["complete"]
    assert status["evaluations"] == 302_000 and status["share"] == pytest.approx(302_000 / 1_002_000)
    assert status["text"] == ("interim: every run at 302,000 of 1,002,000 evaluations (30%); not yet in the file: "
                              "DDE (3 of 5 seeds), PoMS (none)")
    full = {m: [_run(m, s, [0.0] * 51) for s in range(5)] for m in ("mape-iso", "dde", "poms")}
    assert budget_status(full, ["mape-iso", "dde", "poms"], 5, 1_002_000)["complete"]


def test_the_figure_draws_every_source_without_overlapping_labels():
    apply_style()
    sources = {"thesis-kicker": {m: [_run(m, s, [0.01 * i * (1 + s) for i in range(51)]) for s in range(3)]
                                 for m in ("poms", "dde", "mape-iso")},
               "kicker-5x": {"poms": [_run("poms", s, [0.0, 0.1, 0.2], start=500, step=50_000) for s in range(2)]}}
    fig = thesis_budget_figure(sources, 1_002_000)
    axes = fig.axes
    assert len(axes) == 4
    assert len(axes[0].lines) == 3 + 1 + 1  # three bold medians, one thin one, the budget's line
    assert axes[1].get_xscale() == "log"
    fig.canvas.draw()
    assert title_overlaps(fig) == []
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["PoMS", "DDE", "MAPE-Iso", "thesis-kicker (3 seeds)", "kicker-5x (2 seeds)"]
    plt.close(fig)


def test_rows_compare_runs_at_the_evaluations_all_of_them_reached():
    by = {"poms": [_run("poms", 0, [0.0, 0.1, 0.2, 0.3])], "mape-iso": [_run("mape-iso", 0, [0.0, 0.1, 0.15])]}
    cut, least = at_common_budget(by)
    assert least == 42_000
    assert [len(r["log"]) for rs in cut.values() for r in rs] == [3, 3]
    assert len(by["poms"][0]["log"]) == 4  # the runs given are left as they are
