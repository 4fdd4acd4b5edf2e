import json
import math

import numpy as np
import pytest

from thesislib.claims import VERDICTS, ClaimsTable, Evidence, compare, exact


# --- the verdict rules (book/reproduction.md) -------------------------------------------------


def test_holds_needs_direction_three_seeds_and_the_smallest_p_three_seeds_allow():
    ev = compare([3.0, 4.0, 5.0], [1.0, 1.5, 2.0], ">")
    assert ev.verdict == "holds"
    # 3 + 3 seeds: 20 ways to split the pooled ranks, complete separation is 1 of them
    assert ev.p == pytest.approx(1 / 20)
    assert ev.n == 3 and ev.seeds == "3 seeds each"


def test_direction_without_significance_holds_weakly():
    ev = compare([3.0, 1.2, 5.0], [1.0, 1.5, 2.0], ">")  # medians 3 > 1.5, but the ranges overlap
    assert ev.verdict == "holds weakly"
    assert ev.p > 0.05


def test_one_seed_in_the_thesis_direction_holds_weakly_only():
    ev = compare([2.48], [2.35], ">")
    assert ev.verdict == "holds weakly"
    assert "fewer than 3" in ev.rule and ev.seeds == "1 seed each"


def test_significant_other_direction_is_contradicted_even_with_a_scale_argument():
    ev = compare([1.0, 1.1, 1.2], [1.6, 1.7, 1.8], ">", at_scale="the thesis' gap opens after 1e5 evaluations")
    assert ev.verdict == "contradicted"
    assert "significant" in ev.rule and ev.p == pytest.approx(1 / 20)


def test_other_direction_within_spread_is_not_at_this_scale_only_with_evidence_for_scale():
    a, b = [1.3, 1.2, 1.45], [1.68, 1.1, 1.7]
    assert compare(a, b, ">", at_scale="Fig. 5.3: the curves separate late").verdict == "not at this scale"
    assert compare(a, b, ">").verdict == "contradicted"


def test_other_direction_outside_spread_is_contradicted_with_one_seed():
    assert compare([1.30], [1.68], ">", at_scale="a larger run").verdict == "contradicted"


def test_a_tie_is_not_the_thesis_direction():
    ev = compare([2.0, 3.0, 4.0], [2.0, 3.0, 4.0], ">")
    assert ev.verdict == "contradicted" and "no difference" in ev.rule
    assert compare([2.0, 3.0, 4.0], [2.0, 3.0, 4.0], "<", at_scale="Fig. 3.8").verdict == "not at this scale"


def test_less_than_and_paired():
    ev = compare([1.0, 2.0, 3.0], [1.5, 2.6, 3.1], "<", paired=True)
    assert ev.verdict == "holds"
    assert ev.p == pytest.approx(1 / 8)  # 3 paired seeds: 2^3 sign flips
    assert "(paired)" in ev.seeds


def test_against_a_constant_with_many_seeds():
    ev = compare(np.linspace(0.5, 0.9, 20), 0.3, ">", names=("random", "max variance"))
    assert ev.verdict == "holds" and ev.p < 0.001
    assert compare(np.linspace(0.5, 0.9, 20), 0.3, "<").verdict == "contradicted"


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
        (dict(a=[1.0], b=[2.0], expect=">", at_scale="  "), "at_scale"),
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
    table.add("a <b> claim", "Fig. 1: 16", compare([2.48], [2.35], ">"), measured="11 | 12")
    table.add("exact", "eq. 1", exact(True, "ok"))
    path = table.save(tmp_path)
    assert path.name == "claims_ch9_test.json"
    row = json.loads(path.read_text())["claims"][0]
    assert "11 | 12" in row["measured"] and row["seeds"] == "1 seed each"
    assert row["anchor"] == "claim-ch9-1" and row["verdict"] == "holds weakly"
    again = ClaimsTable.load(path)
    assert again.to_dict() == table.to_dict()
    html = table._repr_html_()
    assert "a &lt;b&gt; claim" in html and "verdict-holds-weakly" in html
    assert 'id="claim-ch9-2"' in html
    assert "11 \\| 12" in table.to_markdown()


def test_old_json_without_the_new_fields_still_loads(tmp_path):
    path = tmp_path / "claims_ch1_old.json"
    path.write_text(json.dumps({"chapter": "ch1_old", "scale": "smoke",
                                "claims": [{"claim": "c", "thesis": "t", "measured": "m", "verdict": "holds"}]}))
    table = ClaimsTable.load(path)
    assert table.claims[0].seeds == "exact" and table.claims[0].verdict in VERDICTS


def test_similarity_claims_follow_their_rules():
    from thesislib.claims import similar

    same = similar([10.0, 10.5, 9.8], [10.1, 9.9, 10.4], tolerance=0.1, names=("a", "b"))
    assert same.verdict == "holds" and "tolerance 10%" in same.rule
    assert similar([10.0], [10.2], tolerance=0.1).verdict == "holds weakly"  # one seed never holds
    apart = similar([10.0, 10.1, 10.2], [20.0, 20.5, 21.0], tolerance=0.1)
    assert apart.verdict == "contradicted" and "significantly" in apart.rule
    loose = similar([10.0, 30.0], [14.0, 16.0], tolerance=0.1)  # 33 % apart, too few seeds to test
    assert loose.verdict == "contradicted" and "more than the 10% tolerance" in loose.rule
    with pytest.raises(ValueError, match="tolerance must be positive"):
        similar([1.0], [1.0], tolerance=0)
    with pytest.raises(ValueError, match="b has no number that is not NaN"):
        similar([1.0], [float("nan")], tolerance=0.1)


def test_numbers_rounded_to_zero_carry_no_sign():
    ev = compare([-0.2, -0.1, -0.3], 0.5, "<", fmt=".0f")
    assert "-0" not in ev.summary and "−0" not in ev.summary
