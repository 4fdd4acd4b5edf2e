"""Chapter 5's claim rows (thesislib.qd.studies.chapter5_report) on constructed per-seed coverages:
which rule each row applies, on the tasks where the thesis makes it."""

from __future__ import annotations

import pytest

from thesislib.claims import ClaimsTable
from thesislib.qd.studies.chapter5_report import THESIS_EVALUATIONS, coverage_rows, quality_rows

METHODS = ("poms", "poms-pinv", "dde", "mape-iso")


def _rows(final_of, envs, evaluations=20_500, paired=False):
    table = ClaimsTable("ch9_test", scale="smoke")
    coverage_rows(table, final_of, envs, METHODS, evaluations=evaluations, paired=paired)
    return table


def test_a_clear_poms_lead_on_the_kicker_holds_against_each_method():
    final = {("kicker", "poms"): [9.0, 9.5, 10.0, 10.5, 11.0], ("kicker", "poms-pinv"): [9.2, 9.6, 10.1, 10.4, 10.9],
             ("kicker", "dde"): [7.0, 7.2, 7.4, 7.6, 7.8], ("kicker", "mape-iso"): [5.0, 5.1, 5.2, 5.3, 5.4]}
    table = _rows(final, ["kicker"])
    claims = [c.claim for c in table.claims]
    assert any(c.startswith("§5.4.4") and "each latent-space method" in c for c in claims)
    best = next(c for c in table.claims if c.claim.startswith("A1"))
    # poms-pinv is level with PoMS: PoMS is not significantly the best, and not contradicted
    assert best.verdict == "inconclusive" and "poms-pinv" in best.rule
    latent = next(c for c in table.claims if "each latent-space method" in c.claim)
    assert latent.verdict == "holds" and "mape-isolinedd not in this comparison" in latent.measured
    assert next(c for c in table.claims if c.claim.startswith("§5.3.3.1")).verdict == "holds"
    # paired by seed (shared initial populations): the signed-rank test; the thesis' own row stays unpaired
    paired = _rows(final, ["kicker"], paired=True)
    assert "(paired)" in next(c for c in paired.claims if c.claim.startswith("A1")).seeds
    assert "(paired)" not in next(c for c in paired.claims if "each latent-space method" in c.claim).seeds


def test_the_strikers_are_judged_for_parity_and_convergence_not_for_a_winner():
    final = {("striker2d", "poms"): [4.0, 4.1, 4.2, 4.3, 4.4], ("striker2d", "poms-pinv"): [4.0, 4.1, 4.2, 4.3, 4.4],
             ("striker2d", "dde"): [6.0, 6.1, 6.2, 6.3, 6.4], ("striker2d", "mape-iso"): [4.0, 4.1, 4.2, 4.3, 4.5]}
    table = _rows(final, ["striker2d"], evaluations=10_500)
    claims = {c.claim.rsplit(" on ", 1)[0]: c for c in table.claims}
    assert not any(c.startswith("A1") for c in claims)  # the thesis claims no winner there
    assert claims["A4: PoMS is on par with every other method"].verdict == "contradicted"  # DDE far above
    converge = claims["§5.4.4: all methods converge to the same coverage"]
    assert converge.verdict == "not at this scale" and f"{THESIS_EVALUATIONS:.3g}" in converge.rule
    assert "dde leads" in converge.measured and "holds" in converge.measured  # the run's own disagreement


@pytest.mark.parametrize("change, verdict", [(-0.05, "holds"), (0.30, "contradicted")])
def test_fig_5_8_no_upward_trend_of_the_average_fitness(change, verdict):
    trend = {("kicker", m): [change + 0.01 * i for i in range(5)] for m in METHODS}
    table = ClaimsTable("ch9_test", scale="smoke")
    quality_rows(table, trend, ["kicker"], METHODS)
    (row,) = table.claims
    assert row.verdict == verdict and "no upward trend" in row.claim
