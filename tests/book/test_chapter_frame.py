"""The chapters' opening cost line and closing summary (book/_ext/chapter_frame.py), on made-up inputs."""

from __future__ import annotations

import importlib.util
import re
import subprocess

import pytest

from thesislib.paths import REPO_ROOT

_spec = importlib.util.spec_from_file_location("chapter_frame", REPO_ROOT / "book" / "_ext" / "chapter_frame.py")
frame = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(frame)

STARTED = 1_000_000.0


@pytest.mark.parametrize("mtime, said", [(STARTED + 5, "this build ran them"), (STARTED - 3600, "from its cache")])
def test_the_cost_line_tells_a_run_of_this_build_from_a_cache_hit(mtime, said):
    data = {"mtime": mtime, "runtime": 293.4, "method": "cache", "succeeded": True}
    text = frame.cost_text(data, "book", STARTED)
    assert "At book scale its cells took 4.9 minutes when they last ran" in text
    assert said in text


def test_the_cost_line_gives_seconds_for_short_chapters_and_says_when_nothing_ran():
    assert "took 12 s" in frame.cost_text({"mtime": 0, "runtime": 12.2, "method": "cache"}, "smoke", STARTED)
    assert "failed" in frame.cost_text({"mtime": STARTED, "runtime": 5.0, "method": "cache", "succeeded": False},
                                       "smoke", STARTED)
    assert "did not execute" in frame.cost_text(None, "smoke", STARTED)


def _row(verdict, claim, precomputed=False, kind="thesis"):
    return {"claim": claim, "verdict": verdict, "anchor": f"claim-ch9-{claim}", "precomputed": precomputed,
            "kind": kind}


def test_the_summary_counts_names_and_links_each_claim_once():
    data = {"scale": "smoke", "claims": [
        _row("holds", "a"), _row("contradicted", "b"), _row("holds", "c"), _row("inconclusive", "d", precomputed=True),
        _row("holds", "check", kind="self-check")]}
    out = frame.summary_html(data, lambda anchor: f"#{anchor}")
    assert out.count("claims of the thesis") == 1
    assert "3 claims of the thesis judged by this build at smoke scale:</strong> 2 holds, 1 contradicted." in out
    held = re.search(r"verdict-holds\">holds</span> (.*?)</li>", out).group(1)
    assert '<a href="#claim-ch9-a">#1</a> a' in held and '<a href="#claim-ch9-c">#3</a> c' in held
    assert "From precomputed runs" in out and "1 inconclusive" in out and "#claim-ch9-d" in out
    assert "Self-checks of this project</strong> (not counted): 1 holds" in out
    assert "#claim-ch9-check" not in out  # self-checks are counted, not listed
    assert "not at this scale" not in out  # no empty verdict line


def test_the_summary_escapes_claims():
    out = frame.summary_html({"scale": "book", "claims": [_row("holds", "x < y & z")]}, lambda a: f"#{a}")
    assert "x &lt; y &amp; z" in out


def test_the_findings_say_what_held_and_was_contradicted_first_with_what_was_measured():
    rows = [_row("inconclusive", "a"), _row("holds", "b", precomputed=True), _row("contradicted", "c"),
            _row("undecidable", "d"), _row("holds", "e"), _row("holds", "check", kind="self-check")]
    for k, r in enumerate(rows):
        r.update(measured=f"m{k} < 1", budget="10 % of the thesis'" if k != 4 else "")
    out = frame.findings_html({"scale": "book", "claims": rows}, lambda a: f"#{a}")
    assert "Of the 5 rows judging the thesis' claims (book scale build, precomputed rows included), 3 reach" in out
    items = re.findall(r"<li>(.*?)</li>", out)
    assert [re.search(r"#claim-ch9-(\w+)", i).group(1) for i in items] == ["c", "e", "b"]  # this build's first
    assert "Measured (this build, at 10 % of the thesis&#x27;): m2 &lt; 1" in items[0]
    assert "Measured (this build): m4 &lt; 1" in items[1] and "Measured (precomputed runs, at" in items[2]
    assert "Undecided: 1 inconclusive (" in out and "1 undecidable (" in out and "check" not in out
    none = frame.findings_html({"scale": "smoke", "claims": [_row("undecidable", "a") | {"measured": "x"}]},
                               lambda a: f"#{a}")
    assert "None of the 1 rows" in none and "<li>" not in none


def test_the_reproduction_page_names_the_commit_and_date_of_its_build(tmp_path):
    from datetime import datetime, timezone

    spec = importlib.util.spec_from_file_location("claims_summary", REPO_ROOT / "book" / "_ext" / "claims_summary.py")
    summary = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(summary)
    when = datetime(2026, 12, 24, 23, 5, tzinfo=timezone.utc)
    head = subprocess.run(["git", "-C", str(REPO_ROOT), "rev-parse", "--short=12", "HEAD"], capture_output=True,
                          text=True).stdout.strip()
    line = summary.build_html(REPO_ROOT, when)
    assert f"This build: commit <code>{head}</code>" in line and "2026-12-24 23:05 UTC" in line
    assert "not a git checkout" in summary.build_html(tmp_path, when)


def test_chapter_5s_opening_box_names_what_each_study_runs_from_the_plan():
    """Issue 43: the opening box said "PoMS against MAPE-Iso, Iso+LineDD, DDE and random search on four tasks"
    for a 5-seed comparison of four methods on two tasks; its phrases now come from the plan."""
    spec = importlib.util.spec_from_file_location("book_fixes", REPO_ROOT / "book" / "_ext" / "book_fixes.py")
    fixes = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fixes)
    from thesislib.qd.studies.chapter5 import chapter5_plan

    subs = fixes.caption_substitutions("book")
    core = [st for st in chapter5_plan("book").studies if st.name.startswith("core")]
    assert subs["ch5_core_what"].endswith(" on " + " and ".join(st.envs[0] for st in core))
    assert "MAPE-IsoLineDD" not in subs["ch5_core_what"] and "MAPE-IsoLineDD" in subs["ch5_small_what"]
    assert f"{core[0].seeds} seeds" in subs["ch5_core"] and "1 seed," in subs["ch5_small"]


def _summary_module():
    import sys

    sys.modules.setdefault("chapter_frame", frame)  # claims_summary imports it by name, as Sphinx loads both
    spec = importlib.util.spec_from_file_location("claims_summary", REPO_ROOT / "book" / "_ext" / "claims_summary.py")
    summary = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(summary)
    return summary


def _tables():
    ch4 = [_row("holds", "a"), _row("contradicted", "b", precomputed=True), _row("holds", "c", precomputed=True),
           _row("inconclusive", "d"), _row("holds", "e", kind="self-check")]
    ch5 = [_row("undecidable", f"u{k}") for k in range(3)] + [_row("contradicted", f"x{k}") for k in range(4)]
    for k, r in enumerate(ch4 + ch5):
        r.update(measured=f"m{k}", thesis="t", budget="", seeds="5 seeds")
    return [{"chapter": "ch4_parameter_manifolds", "scale": "book", "claims": ch4},
            {"chapter": "ch5_policy_manifold_search", "scale": "book", "claims": ch5}]


def test_the_reproduction_page_puts_findings_first_counts_precomputed_apart_and_the_machine_last():
    """Issue 43: the page opened with tallies and CPU flags; the precomputed rows' verdicts were no tally."""
    out = _summary_module().summary_html(_tables(), lambda chapter, anchor: f"{chapter}.html#{anchor}")
    order = [out.index(s) for s in ('class="claims-findings"', 'class="claims-matrix"',
                                    "claims-matrix-precomputed", 'class="claims-list"', 'class="claims-build"',
                                    'class="claims-machine"')]
    assert order == sorted(order), order
    built, pre = out.split("claims-matrix-precomputed")[0], out.split("claims-matrix-precomputed")[1]
    pre = pre.split('class="claims-filter"')[0]
    # the precomputed matrix: ch4 only (1 holds, 1 contradicted), total 2; the build's: ch4 2 rows, ch5 7
    assert "ch5" not in pre and re.findall(r'claims-total">(\d+)<', pre) == ["2", "2"]
    assert re.findall(r'claims-total">(\d+)<', built) == ["2", "7", "9"]
    assert 'href="ch4_parameter_manifolds.html#claim-ch9-b"' in out.split("claims-matrix")[0]  # a finding, linked


def test_the_landing_summary_names_the_findings_of_each_chapter_with_links_and_counts():
    summary = _summary_module()
    out = summary.landing_html(_tables(), lambda chapter, anchor: f"../{chapter}.html#{anchor}",
                               lambda chapter: f"../{chapter}.html")
    ch4, ch5 = out.split('<li><strong>')[1:]
    assert "2 claims at book scale: 1 holds, 1 inconclusive; 2 rows on precomputed runs: 1 holds, 1 contradicted" in ch4
    assert re.findall(r"#claim-ch9-(\w+)", ch4) == ["a", "b", "c"]  # this build's first, then contradicted first
    assert "e" not in re.findall(r"#claim-ch9-(\w+)", out)  # self-checks are not findings
    assert len(re.findall(r"#claim-ch9-x", ch5)) == summary.LANDING_FINDINGS
    assert f"{4 - summary.LANDING_FINDINGS} more on the chapter" in ch5
    assert summary._short("PoMS covers more (precomputed, 100,500 evaluations (5 seeds))") == "PoMS covers more"
    one = summary.landing_html([{"chapter": "tutorial_x", "scale": "smoke", "claims": [_row("undecidable", "a")]}],
                               lambda c, a: None, lambda c: None)
    assert "1 claim at smoke scale: 1 undecidable." in one
