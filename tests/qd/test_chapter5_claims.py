"""Chapter 5's claim rows (thesislib.qd.studies.chapter5_report) on constructed per-seed coverages:
which rule each row applies, on the tasks where the thesis makes it, framed as the thesis frames it
(issue 40), each against its declared design (thesislib.claims.designs.ch5)."""

from __future__ import annotations

import pytest

from thesislib.claims import ClaimsTable
from thesislib.qd.studies.chapter5_report import THESIS_EVALUATIONS, coverage_rows, quality_rows, relative_increase

METHODS = ("poms", "poms-pinv", "dde", "mape-iso")


def _rows(final_of, envs, evaluations=20_500, paired=False):
    table = ClaimsTable("ch9_test", scale="book")
    coverage_rows(table, final_of, envs, METHODS, evaluations=evaluations, paired=paired)
    return table


def _row(table, start):
    return next(c for c in table.claims if c.claim.startswith(start))


KICKER = {("kicker", "poms"): [9.0, 9.5, 10.0, 10.5, 11.0], ("kicker", "poms-pinv"): [9.2, 9.6, 10.1, 10.4, 10.9],
          ("kicker", "dde"): [7.0, 7.2, 7.4, 7.6, 7.8], ("kicker", "mape-iso"): [5.0, 5.1, 5.2, 5.3, 5.4]}


def test_a1_and_a4_judge_poms_against_the_thesis_rivals_only():
    table = _rows(KICKER, ["kicker"], paired=True)
    # A1 is PoMS against MAPE-Iso; PoMS-pinv level with PoMS no longer stops it (it is the book's variant)
    a1 = _row(table, "A1")
    assert a1.verdict == "holds" and "MAPE-Iso" in a1.claim and "(paired)" in a1.seeds and a1.design == "ch5.A1[core]"
    a4 = _row(table, "A4")
    assert a4.verdict == "holds" and "poms-pinv" not in a4.measured.split("not in this comparison")[0]
    assert ("relative increase over the next best (dde) +35 %" in a4.measured
            and "the thesis' 9 % is outside" in a4.measured)
    assert "mape-isolinedd not in this comparison" in a4.measured
    # §5.4.4 is the thesis' own unpaired test and a claim at convergence: not at this scale at 20,500
    latent = _row(table, "§5.4.4")
    assert latent.verdict == "not at this scale" and "at convergence" in latent.rule and "here: holds" in latent.rule
    assert "(paired)" not in latent.seeds
    at_budget = ClaimsTable("ch9_test", scale="book")
    coverage_rows(at_budget, KICKER, ["kicker"], METHODS, evaluations=THESIS_EVALUATIONS, paired=True)
    assert _row(at_budget, "§5.4.4").verdict == "holds"


def test_a4_is_contradicted_when_a_rival_leads_and_its_interval_says_so():
    behind = dict(KICKER)
    behind[("kicker", "mape-iso")] = [12.0, 12.5, 13.0, 13.5, 14.0]
    a4 = _row(_rows(behind, ["kicker"], paired=True), "A4")
    # 5 pairs: p = 1/32 for the rival, Holm over 2 rivals gives 1/16 > 0.05: inconclusive, not contradicted
    assert a4.verdict == "inconclusive" and "Holm" in a4.rule
    inc, low, high, nxt = relative_increase(behind[("kicker", "poms")], {"mape-iso": behind[("kicker", "mape-iso")],
                                                                          "dde": behind[("kicker", "dde")]}, True)
    assert nxt == "mape-iso" and low <= inc <= high < 0


def test_the_strikers_are_judged_for_parity_and_convergence_not_for_a_winner():
    final = {("striker2d", "poms"): [4.0, 4.1, 4.2, 4.3, 4.4], ("striker2d", "poms-pinv"): [4.0, 4.1, 4.2, 4.3, 4.4],
             ("striker2d", "dde"): [6.0, 6.1, 6.2, 6.3, 6.4], ("striker2d", "mape-iso"): [4.0, 4.1, 4.2, 4.3, 4.5]}
    table = _rows(final, ["striker2d"], evaluations=10_500)
    claims = {c.claim.rsplit(" on ", 1)[0]: c for c in table.claims}
    assert not any(c.startswith("A1") for c in claims)  # the thesis claims no winner there
    # both at convergence: not at this scale at 1 % of the thesis' budget, whatever the run shows
    par = claims["A4: PoMS is on par with the state-of-the-art methods"]
    assert par.verdict == "not at this scale" and "here: contradicted" in par.rule  # DDE far above
    converge = claims["§5.4.4: all methods converge to the same coverage"]
    assert converge.verdict == "not at this scale" and "at convergence" in converge.rule
    assert "dde 6.20 %" in converge.measured  # medians of every method, none picked from the data
    at_budget = ClaimsTable("ch9_test", scale="book")
    coverage_rows(at_budget, final, ["striker2d"], METHODS, evaluations=THESIS_EVALUATIONS)
    assert _row(at_budget, "§5.4.4").verdict == "contradicted"  # DDE beyond ±10 % of MAPE-Iso


# every method falling: 1/32 each, but Holm over the 3 methods needs 3/32 <= 0.05: no contradiction at 5 seeds
@pytest.mark.parametrize("change, verdict", [(0.05, "holds"), (-0.30, "inconclusive"), (0.0, "inconclusive")])
def test_fig_5_8_a_slight_upward_trend_per_method_on_the_kicker(change, verdict):
    trend = {("kicker", m): [change + 0.01 * (i - 2) for i in range(5)] for m in METHODS}
    table = ClaimsTable("ch9_test", scale="book")
    quality_rows(table, trend, ["kicker"], METHODS)
    (row,) = table.claims
    assert "slight upward trend" in row.claim and "upwards trend" in row.thesis
    assert row.verdict == verdict and "poms-pinv" not in row.measured  # the thesis' methods only
    assert row.design == "ch5.fig5.8-up[core]"


def test_a_labelled_study_is_judged_on_its_main_line():
    """Issue 41's file: every run carries the label thesis-budget; the chapter judges MAPE-Iso, DDE and PoMS
    as the thesis ran it (the authors' bookkeeping), not the book's PoMS beside them."""
    from thesislib.qd.studies.chapter5 import main_variants
    from thesislib.qd.studies.chapter5_report import split_precomputed

    main = main_variants("thesis-kicker")
    assert main["poms"] == "authors-bookkeeping-thesis-budget" and main["mape-iso"] == main["dde"] == "thesis-budget"
    runs = [{"env": "kicker", "method": m, "variant": v, "seed": s} for s in range(2) for m, v in
            [("mape-iso", "thesis-budget"), ("poms", "authors-bookkeeping-thesis-budget"), ("poms", "thesis-budget")]]
    envs, methods, by = split_precomputed(runs, ("poms", "dde", "mape-iso"), main)
    assert envs == ["kicker"] and methods == ["poms", "mape-iso"]
    assert {r["variant"] for r in by[("kicker", "poms")]} == {"authors-bookkeeping-thesis-budget"}
    assert split_precomputed(runs, ("poms", "mape-iso"))[1] == []  # without it, no run is a method's defaults
    assert main_variants("kicker-5x") == {}
