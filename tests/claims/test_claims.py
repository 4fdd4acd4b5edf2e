import json
import math

import numpy as np
import pytest

from thesislib.claims import VERDICTS, ClaimsTable, Evidence, all_of, best, compare, exact, seeds_needed, similar
from thesislib.claims.designs import Design

EXACT = Design("t.exact", "a computation", "eq. 1", "exact")
THREE = Design("t.three", "a is larger", "Fig. 1", "unpaired", ">", units={"": 3})


# --- the verdict rules (book/reproduction.md) -------------------------------------------------
# Constructed seeds for each outcome, in both directions: the same noise gets the same word whatever its sign.


def test_holds_needs_significance_at_005_and_three_seeds_reach_it_only_by_separation():
    ev = compare([3.0, 4.0, 5.0], [1.0, 1.5, 2.0], ">")
    assert ev.verdict == "holds" and ev.lean == "thesis"
    # 3 + 3 seeds: 20 ways to split the pooled ranks, complete separation is 1 of them
    assert ev.p == pytest.approx(1 / 20)
    assert ev.n == 3 and ev.seeds == "3 seeds each"


def test_significant_differences_either_way_get_mirror_verdicts():
    a, b = [3.0, 4.0, 5.0, 6.0, 7.0], [1.0, 1.5, 2.0, 2.5, 2.9]
    up, down = compare(a, b, ">"), compare(a, b, "<")
    assert (up.verdict, down.verdict) == ("holds", "contradicted")
    assert up.p == down.p == pytest.approx(1 / 252) and "the other direction" in down.rule


@pytest.mark.parametrize("expect", [">", "<"])
def test_a_non_significant_difference_is_inconclusive_in_both_directions(expect):
    a, b = [3.0, 1.2, 5.0, 2.2, 2.6], [1.0, 1.5, 2.0, 2.4, 2.7]  # medians 2.6 > 2.0, ranges overlap
    ev = compare(a, b, expect)
    assert ev.verdict == "inconclusive" and ev.p > 0.05
    assert ev.lean == ("thesis" if expect == ">" else "other")
    assert ("leans the thesis' way" if expect == ">" else "leans the other way") in ev.rule
    assert "more seeds" in ev.rule


def test_one_seed_is_undecidable_either_way_and_says_how_many_seeds_would_decide():
    for a, b in (([2.48], [2.35]), ([1.30], [1.68])):
        ev = compare(a, b, ">")
        assert ev.verdict == "undecidable" and ev.seeds == "1 seed each" and ev.p_min == pytest.approx(0.5)
        assert "smallest possible p = 0.5" in ev.rule and "3 per side can" in ev.rule


def test_the_level_is_never_inflated_to_the_smallest_p_the_seeds_allow():
    # 3 paired units or 3 seeds against a constant: p >= 1/8, so never significant at 0.05
    ev = compare([1.0, 2.0, 3.0], [1.5, 2.6, 3.1], "<", paired=True)
    assert ev.verdict == "undecidable" and ev.p == pytest.approx(1 / 8)
    assert "(paired)" in ev.seeds and "5 pairs can" in ev.rule and "undecidable at this design" in ev.rule
    assert compare([1.0, 2.0, 3.0], 0.0, ">").verdict == "undecidable"
    # a design that can decide but did not: inconclusive, not undecidable
    assert compare([1.0, 2.0, 3.0, 4.0, 5.0], [1.5, 1.6, 3.1, 3.9, 5.2], ">", paired=True).verdict == "inconclusive"
    assert compare([1.0, 2.0, 3.0, 4.0, 5.0], 0.0, ">").verdict == "holds"  # 5 seeds: p = 1/32
    assert seeds_needed(paired=True) == 5 and seeds_needed(paired=False) == 3


def test_a_tie_is_inconclusive_not_a_verdict():
    ev = compare([2.0, 3.0, 4.0], [2.0, 3.0, 4.0], ">")
    assert ev.verdict == "inconclusive" and ev.lean == "none" and "no difference" in ev.rule


def test_not_at_this_scale_only_for_a_budget_the_run_does_not_reach_whatever_the_lean():
    for a, b in (([1.3, 1.2, 1.45], [1.68, 1.1, 1.7]), ([3.0, 4.0, 5.0], [1.0, 1.5, 2.0]),
                 ([1.0, 1.1, 1.2], [1.6, 1.7, 1.8])):
        ev = compare(a, b, ">", budget=(1e4, 1e6))
        assert ev.verdict == "not at this scale" and "1.0% of it" in ev.rule
    assert compare([3.0, 4.0, 5.0], [1.0, 1.5, 2.0], ">", budget=(1e6, 1e6)).verdict == "holds"


def test_best_is_an_intersection_union_test():
    poms, dde, iso = [5.0, 6.0, 7.0, 8.0, 9.0], [1.0, 2.0, 3.0, 4.0, 5.5], [0.0, 1.0, 1.5, 2.0, 2.5]
    ev = best({"poms": poms, "dde": dde, "iso": iso}, "poms")
    assert ev.verdict == "holds" and ev.p == pytest.approx(max(compare(poms, dde, ">").p, compare(poms, iso, ">").p))
    # significantly ahead of one, level with another: not best, and not contradicted either
    level = best({"poms": poms, "dde": [5.5, 6.5, 7.5, 8.5, 4.0], "iso": iso}, "poms")
    assert level.verdict == "inconclusive" and "against dde" in level.rule
    # significantly behind any one of them contradicts it, however far ahead of the others
    behind = best({"poms": poms, "dde": [10.0, 11.0, 12.0, 13.0, 14.0], "iso": iso}, "poms")
    assert behind.verdict == "contradicted" and "against dde: Holm-adjusted p = 0.0079" in behind.rule
    assert behind.p == pytest.approx(2 / 252)  # the smallest p of 5 vs 5, times the two comparisons
    with pytest.raises(ValueError, match="claimed 'x' is not one of"):
        best({"a": [1.0], "b": [2.0]}, "x")


def test_one_rival_ahead_at_an_unadjusted_005_among_several_is_no_contradiction():
    """Holm's adjustment over the rivals (issue 40): 5 paired seeds all behind one rival give p = 1/32,
    contradicting alone, not among three rivals (3/32 > 0.05); beyond 0.05 after adjustment it is."""
    poms = [1.0, 2.0, 3.0, 4.0, 5.0]
    ahead = [x + 1 for x in poms]
    level = [3.0, 1.0, 5.0, 2.0, 4.0]
    alone = best({"poms": poms, "dde": ahead}, "poms", paired=True)
    assert alone.verdict == "contradicted" and alone.p == pytest.approx(1 / 32)
    among = best({"poms": poms, "dde": ahead, "iso": level, "pca": level}, "poms", paired=True)
    assert among.verdict == "inconclusive" and among.p == pytest.approx(3 / 32)
    assert "leans against dde (p = 0.031 one-sided, Holm-adjusted over 3 comparisons 0.094 > 0.05)" in among.rule
    far = best({"poms": poms, "dde": [x + 10 for x in poms], "iso": level}, "poms")  # unpaired: 1/252 x 2
    assert far.verdict == "contradicted" and far.p == pytest.approx(2 / 252)


@pytest.mark.long  # seconds: out of make test-fast
@pytest.mark.parametrize("paired", [False, True])
def test_best_over_rivals_of_one_distribution_rarely_holds_or_is_contradicted(paired):
    """On random data from one distribution, "best" over 3-6 rivals at 3-5 seeds says "contradicted" in at
    most 5 % of cases and "holds" in at most 5 % (issue 40; before Holm, contradicted in 12-16 %)."""
    rng = np.random.default_rng(40)
    for seeds in (3, 5):
        for rivals in (3, 6):
            verdicts = [best({f"m{i}": rng.standard_normal(seeds) for i in range(rivals + 1)}, "m0",
                             paired=paired).verdict for _ in range(150)]
            share = {v: verdicts.count(v) / len(verdicts) for v in ("holds", "contradicted")}
            assert share["holds"] <= 0.05 and share["contradicted"] <= 0.05, (seeds, rivals, share)


def test_holm_adjusts_step_down():
    from thesislib.claims.verdicts import holm

    assert holm({"a": 0.01, "b": 0.04, "c": 0.03}) == pytest.approx({"a": 0.03, "b": 0.06, "c": 0.06})
    assert holm({"a": 0.5, "b": 0.9}) == pytest.approx({"a": 1.0, "b": 1.0})


def test_all_of_joins_comparisons_and_needs_evidence():
    parts = {"iso": compare([3.0, 4.0, 5.0], [1.0, 1.5, 2.0], ">"), "pca": compare([3.0], [2.0], ">")}
    # "pca" cannot hold at 1 seed a side, and neither part could be contradicted after Holm over two
    # (2 x 1/20 > 0.05): undecidable
    assert all_of(parts).verdict == "undecidable"
    # no part can reach 0.05 after Holm over two: undecidable, whatever the data
    tiny = {"a": compare([3.0], [2.0], ">"), "b": compare([1.0, 2.0], [3.0, 4.0], ">")}
    assert all_of(tiny).verdict == "undecidable" and all_of(tiny).p_min == pytest.approx(0.5)
    # 3 + 3 seeds can hold (every part at p_min 1/20), though a Holm-adjusted contradiction over 2 cannot be
    # reached: inconclusive
    three = {"a": compare([3.0, 4.0, 5.0], [1.0, 1.5, 2.0], ">"), "b": compare([3.0, 4.0, 5.0], [2.5, 3.5, 4.5], ">")}
    assert all_of(three).verdict == "inconclusive"
    with pytest.raises(ValueError, match="parts must be Evidence"):
        all_of({"x": 0.3})
    with pytest.raises(ValueError, match="parts is empty"):
        all_of({})


def test_nan_seeds_are_dropped_and_counted_inf_is_a_value():
    ev = compare([3.0, 4.0, 5.0, math.nan], [1.0, 1.5, 2.0], ">")
    assert ev.verdict == "holds" and "1 NaN dropped" in ev.seeds
    never = compare([math.inf, math.inf, math.inf], [2.0, 3.0, 4.0], ">")  # "never" vs a trial number
    assert never.verdict == "holds"
    assert "∞" in never.summary


def test_all_nan_is_an_error_naming_the_field():
    with pytest.raises(ValueError, match="^b has no number"):
        compare([1.0, 2.0], [math.nan, math.nan], ">")


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(a=[1.0], b=[2.0], expect=">="), "expect"),
        (dict(a=[], b=[2.0], expect=">"), "a is empty"),
        (dict(a=["x"], b=[2.0], expect=">"), "a must be numbers"),
        (dict(a=[1.0, 2.0], b=[1.0], expect=">", paired=True), "paired"),
        (dict(a=[1.0], b=[2.0], expect=">", budget=(1.0,)), "budget must be"),
        (dict(a=[1.0], b=[2.0], expect=">", budget=(0, 5)), "budget must be positive"),
        (dict(a=[1.0], b=math.nan, expect=">"), "b is NaN"),
    ],
)
def test_bad_input_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        compare(**kwargs)


def test_exact_checks():
    assert exact(True, "err 1e-12").verdict == "holds"
    assert exact(np.bool_(False)).verdict == "contradicted"
    with pytest.raises(ValueError, match="passed must be a bool"):
        exact(0.3)


# --- the table ----------------------------------------------------------------------------------


def test_unknown_verdict_is_rejected():
    with pytest.raises(ValueError, match="verdict must be one of"):
        Evidence("probably", "rule", "summary")


def test_add_needs_evidence():
    table = ClaimsTable("t", scale="smoke")
    with pytest.raises(ValueError, match="evidence must come from"):
        table.add("c", "t", "holds")


def test_save_load_round_trip_html_and_anchors(tmp_path):
    table = ClaimsTable("ch9_test", scale="smoke")
    table.add("a <b> claim", "Fig. 1: 16", compare([2.48, 2.5, 2.6], [2.35, 2.7, 2.2], ">"), measured="11 | 12",
              design=THREE)
    table.add("exact", "eq. 1", exact(True, "ok"), design=EXACT)
    path = table.save(tmp_path)
    assert path.name == "claims_ch9_test.json"
    row = json.loads(path.read_text())["claims"][0]
    assert "11 | 12" in row["measured"] and row["seeds"] == "3 seeds each"
    assert row["anchor"] == "claim-ch9-1" and row["verdict"] == "inconclusive" and row["kind"] == "thesis"
    again = ClaimsTable.load(path)
    assert again.to_dict() == table.to_dict()
    html = table._repr_html_()
    assert "a &lt;b&gt; claim" in html and "verdict-inconclusive" in html
    assert 'id="claim-ch9-2"' in html and "design t.three; smallest reachable p 0.05" in html
    assert row["design"] == "t.three" and row["p_min"] == pytest.approx(0.05)
    assert "11 \\| 12" in table.to_markdown()


def test_old_json_without_the_new_fields_still_loads(tmp_path):
    path = tmp_path / "claims_ch1_old.json"
    path.write_text(json.dumps({"chapter": "ch1_old", "scale": "smoke",
                                "claims": [{"claim": "c", "thesis": "t", "measured": "m", "verdict": "holds"}]}))
    table = ClaimsTable.load(path)
    assert table.claims[0].seeds == "exact" and table.claims[0].verdict in VERDICTS


def test_similarity_needs_an_equivalence_test():
    from thesislib.claims import similar

    same = similar([10.0, 10.1, 9.9, 10.05, 9.95], [10.0, 10.02, 9.98, 10.01, 9.99], tolerance=0.1)
    assert same.verdict == "holds" and "equivalent within ±10%" in same.rule
    # within the margin but too few seeds to show it: inconclusive, never holds
    few = similar([10.0, 10.9, 9.2], [10.1, 9.6, 10.4], tolerance=0.1)
    assert few.verdict == "inconclusive" and few.lean == "thesis"
    one = similar([10.0], [10.2], tolerance=0.1)
    assert one.verdict == "undecidable" and "cannot show it" in one.rule
    # significantly beyond the margin, either side: contradicted
    for far in ([20.0, 21.0, 22.0, 23.0, 24.0], [1.0, 2.0, 3.0, 4.0, 5.0]):
        apart = similar(far, [10.0, 10.1, 10.2, 10.3, 10.4], tolerance=0.1)
        assert apart.verdict == "contradicted" and "significantly" in apart.rule
    # noisy and apart, but not significantly beyond the margin: inconclusive
    assert similar([10.0, 30.0, 20.0], [14.0, 16.0, 15.0], tolerance=0.1).verdict == "inconclusive"
    # against a constant, with an absolute margin
    against = similar([1.0, 1.01, 0.99, 1.02, 0.98], 1.0, tolerance=0.1, relative=False)
    assert against.verdict == "holds" and against.n == 5 and against.seeds == "5 seeds"
    assert similar([1.0, 2.0], [1.0, 2.0], tolerance=0.1, budget=(10, 100)).verdict == "not at this scale"
    with pytest.raises(ValueError, match="tolerance must be positive"):
        similar([1.0], [1.0], tolerance=0)
    with pytest.raises(ValueError, match="b has no number that is not NaN"):
        similar([1.0], [float("nan")], tolerance=0.1)


def test_self_checks_are_kept_apart_from_thesis_claims(tmp_path):
    table = ClaimsTable("ch9_test", scale="smoke")
    table.add("claim", "Fig. 1", exact(True, "ok"), design=EXACT)
    table.add("the two runs used matched steps", "(this book)", exact(False, "no"), self_check=True, design=EXACT)
    assert [c.kind for c in table.claims] == ["thesis", "self-check"]
    assert table.thesis_claims == table.claims[:1] and table.self_checks == table.claims[1:]
    html = table._repr_html_()
    assert html.index("Self-checks of this project") > html.index('id="claim-ch9-1"')
    assert ClaimsTable.load(table.save(tmp_path)).self_checks[0].kind == "self-check"


def test_numbers_rounded_to_zero_carry_no_sign():
    ev = compare([-0.2, -0.1, -0.3], 0.5, "<", fmt=".0f")
    assert "-0" not in ev.summary and "−0" not in ev.summary


def test_every_row_is_checked_against_its_declared_design():
    table = ClaimsTable("ch9_test", scale="book")
    with pytest.raises(ValueError, match="design is required"):
        table.add("c", "t", exact(True))
    with pytest.raises(ValueError, match="'ch9.nothing' is not declared"):
        table.add("c", "t", exact(True), design="ch9.nothing")
    with pytest.raises(ValueError, match="declares test='unpaired', but the row is an exact check"):
        table.add("c", "t", exact(True), design=THREE)
    # other seeds than declared: the design must change first
    with pytest.raises(ValueError, match="declares 3 per side at book scale"):
        table.add("c", "t", compare([1.0, 2.0, 3.0, 4.0], [0.0, 1.0, 2.0, 3.0], ">"), design=THREE)
    # seeds by scale, and rivals: the number of comparisons joined must match
    by_scale = Design("t.scaled", "a beats each rival", "Fig. 2", "paired", ">", rivals=("b", "c"),
                      units={"": {"smoke": 2, "book": 5}})
    assert by_scale.p_min("smoke") == 0.25 and by_scale.p_min("book") == 1 / 32 and not by_scale.decidable("smoke")
    five = [1.0, 2.0, 3.0, 4.0, 5.0]
    with pytest.raises(ValueError, match="declares 2 comparison"):
        table.add("c", "t", compare(five, [0.0] * 5, ">", paired=True), design=by_scale)
    row = table.add("c", "t", best({"a": five, "b": [0.0] * 5, "c": [0.5] * 5}, "a", paired=True), design=by_scale)
    assert row.verdict == "holds" and row.design == "t.scaled"
    # NaN seeds dropped: fewer than declared is allowed, and said in the row
    assert table.add("c", "t", compare([1.0, 2.0, float("nan")], [0.0, 0.5, 1.0], ">"), design=THREE).p_min == 0.1
    with pytest.raises(ValueError, match="variant 'walker' is not declared"):
        table.add("c", "t", compare([1.0, 2.0, 3.0], [0.0, 0.5, 1.0], ">"), design=THREE, variant="walker")
    with pytest.raises(ValueError, match="say where the margin"):
        Design("t.m", "alike", "Fig. 3", "equivalence", units={"": 3}, margin=0.1)


def test_a_claim_at_convergence_is_not_at_this_scale_below_the_thesis_budget():
    converged = Design("t.conv", "all converge to the same value", "§5.4.4", "equivalence", units={"": 5},
                       margin=0.1, margin_source="the book's 10 %", at_convergence=True)
    table = ClaimsTable("ch9_test", scale="book", budget=(100, 1000, "evaluations"))
    same = [10.0, 10.1, 9.9, 10.05, 9.95]
    row = table.add("c", "t", similar(same, same, tolerance=0.1), design=converged)
    assert row.verdict == "not at this scale" and "at convergence" in row.rule and "here: holds" in row.rule
    assert table.add("c", "t", similar(same, same, tolerance=0.1), design=converged, budget=None).verdict == "holds"


def test_the_registry_declares_every_design_once_with_its_smallest_p():
    from thesislib.claims import designs

    rows = designs.rows()
    assert len({r["key"] for r in rows}) == len(rows)
    for r in rows:
        assert set(r["p_min"]) == {"smoke", "book", "full"}


@pytest.mark.long  # seconds: out of make test-fast
def test_large_unpaired_samples_do_not_overflow_the_smallest_p():
    big = np.linspace(0.0, 1.0, 600)
    ev = compare(big + 0.5, big, ">")
    assert ev.verdict == "holds" and ev.p_min == 0.0
    assert similar(big, big, tolerance=0.5).verdict == "holds"
    assert Design("t.big", "large", "x", "unpaired", ">", units={"": 600}).p_min("book") == 0.0


def test_the_decision_is_a_few_symmetric_lines_apart_from_the_wording():
    from thesislib.claims.verdicts import decide, significant

    assert decide("thesis", 0.03, 0.97, 0.03) == "holds" and decide("other", 0.97, 0.03, 0.03) == "contradicted"
    assert decide("thesis", 0.2, 0.8, 0.03) == decide("other", 0.8, 0.2, 0.03) == "inconclusive"
    assert decide("thesis", 0.0625, 0.9375, 0.0625) == decide("none", 0.5, 0.5, 0.0625) == "undecidable"
    assert decide("thesis", 0.01, 0.99, 0.01, beyond=True) == "not at this scale"
    assert significant(0.05 + 1e-13) and not significant(0.0501)


def test_an_excerpt_shows_rows_of_its_table_linked_to_them_and_refuses_others():
    table = ClaimsTable("ch5_x", "smoke")
    ev = exact(True, "exact check")
    for name in ("first", "second", "third"):
        table.add(name, "thesis", ev, design=EXACT)
    part = table.excerpt(table.claims[1:], caption="rows 2 and 3, judged on a file")
    page = part._repr_html_()
    assert 'href="#claim-ch5-2">2<' in page and 'href="#claim-ch5-3">3<' in page and "first" not in page
    assert "id=" not in page and 'class="claims-table claims-excerpt"' in page  # no anchor twice on a page
    assert repr(part).splitlines()[1:] == ["#2 holds: second", "#3 holds: third"]
    other = ClaimsTable("ch5_y", "smoke")
    other.add("second", "thesis", ev, design=EXACT)
    with pytest.raises(ValueError, match="rows must be rows of this table"):
        table.excerpt(other.claims, caption="x")
    with pytest.raises(ValueError, match="caption is empty"):
        table.excerpt(table.claims, caption=" ")
