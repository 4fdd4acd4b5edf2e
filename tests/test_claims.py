import json

import pytest

from thesislib.claims import ClaimsTable, judge


def test_judge_order():
    assert judge(True, weakly=True) == "holds"
    assert judge(False, weakly=True) == "holds weakly"
    assert judge(False, scale_limited=True) == "not at this scale"
    assert judge(False) == "contradicted"


def test_unknown_verdict_is_rejected():
    table = ClaimsTable("t", scale="smoke")
    with pytest.raises(ValueError, match="verdict must be one of"):
        table.add("c", "t", "m", "probably")


def test_save_load_round_trip_and_html(tmp_path):
    table = ClaimsTable("ch9", scale="smoke")
    table.add("a <b> claim", "Fig. 1: 16", "11 | 12", "holds weakly")
    path = table.save(tmp_path)
    assert path.name == "claims_ch9.json"
    assert json.loads(path.read_text())["claims"][0]["measured"] == "11 | 12"
    again = ClaimsTable.load(path)
    assert again.to_dict() == table.to_dict()
    html = table._repr_html_()
    assert "a &lt;b&gt; claim" in html and "verdict-holds-weakly" in html
    assert "11 \\| 12" in table.to_markdown()
