"""Every chapter notebook runs top to bottom at smoke scale (jupytext -> ipynb -> nbmake)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import jupytext
import pytest
import qd_digests

from thesislib import output_lint
from thesislib.paths import REPO_ROOT

NOTEBOOKS = sorted((REPO_ROOT / "notebooks").glob("*.md"))


@pytest.mark.slow
@pytest.mark.parametrize("source", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_at_smoke_scale(source, tmp_path, smoke_env):
    notebook = jupytext.read(source)
    target = tmp_path / f"{source.stem}.ipynb"
    jupytext.write(notebook, target)
    env = {k: v for k, v in smoke_env.items() if k != "MPLBACKEND"}  # the kernel's inline backend, as in the book:
    # figures are drawn, so the output lint sees them
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "--nbmake", "--nbmake-timeout=600", "--overwrite", "-p", "no:cacheprovider",
         "-q", str(target)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, f"{source.name} failed at smoke scale:\n{proc.stdout[-6000:]}\n{proc.stderr[-3000:]}"
    # what a reader sees (issue 23): the output lint of the executed notebook
    problems = output_lint.lint_notebook(target, source.name)
    assert not problems, f"{source.name}: the output lint found\n" + "\n".join(map(str, problems))
    chapter = _table_name(source)
    saved = tmp_path / "results" / "smoke" / f"claims_{chapter}.json"
    assert saved.is_file(), f"{source.name} did not save its claims table ({saved.name})"
    rows = json.loads(saved.read_text(encoding="utf-8"))["claims"]
    assert rows and all(r["verdict"] for r in rows), f"{source.name} saved an empty claims table"
    garbled = [r["claim"] for r in rows if names_one_side_twice(r["claim"])]
    assert not garbled, f"{source.name}: claims that compare a method with itself: {garbled}"
    # the verdict rules (issue 21): no row holds or is contradicted by seeds without a significant test
    for r in rows:
        if r["verdict"] in ("holds", "contradicted") and r["seeds"] != "exact":
            assert r["p"] is not None and r["p"] <= 0.05 + 1e-12, f"{source.name}: {r['claim']!r} ({r['verdict']})"
    # the numbers and verdicts recorded for the notebook (tests/qd_digests.py; issue 21 re-recorded them)
    assert qd_digests.claims_digest(saved) == qd_digests.expected_layout()[f"claims/{source.stem}"], (
        f"{source.name}: its claims at smoke scale changed")


#: a comparison's two sides: "<subject> covers ... than <object>" (issue 43: "A2: without the Jacobian, PoMS
#: covers less than PoMS" named one method on both sides)
_SIDES = re.compile(r"(?:^|, |: )([^,:]+?) (?:covers|reaches|beats|discovers|is|gives|finds|trains)\b[^,;]*? "
                    r"(?:than|over|as) (?:the )?([^,;()]+?)(?: on [\w-]+)?\s*(?:$|[,;(.])")


def names_one_side_twice(claim: str) -> bool:
    """Whether a claim compares a method with itself (the same words on both sides of its comparison)."""
    m = _SIDES.search(claim)
    return bool(m) and m.group(1).strip().lower() == m.group(2).strip().lower()


def test_a_claim_that_compares_a_method_with_itself_is_caught():
    assert names_one_side_twice("A2: without the Jacobian, PoMS covers less than PoMS on kicker")
    assert not names_one_side_twice("A2: PoMS without the Jacobian covers less than PoMS on kicker")
    assert not names_one_side_twice("A1: PoMS reaches a higher coverage than MAPE-Iso on kicker")


def _table_name(source: Path) -> str:
    found = re.findall(r'ClaimsTable\(\s*"([^"]+)"', source.read_text(encoding="utf-8"))
    assert len(found) == 1, f"{source.name} must create exactly one ClaimsTable; found {found}"
    return found[0]


def test_every_notebook_has_a_jupytext_header_and_a_claims_table():
    assert NOTEBOOKS, "no notebooks found"
    for source in NOTEBOOKS:
        text = source.read_text(encoding="utf-8")
        assert text.startswith("---\njupytext:"), f"{source.name} lacks the jupytext header"
        assert "ClaimsTable(" in text and "table.save()" in text, f"{source.name} does not end with a claims table"
