"""Every chapter notebook runs top to bottom at smoke scale (jupytext -> ipynb -> nbmake)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import jupytext
import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.md"))


@pytest.mark.slow
@pytest.mark.parametrize("source", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_at_smoke_scale(source, tmp_path, smoke_env):
    notebook = jupytext.read(source)
    target = tmp_path / f"{source.stem}.ipynb"
    jupytext.write(notebook, target)
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "--nbmake", "--nbmake-timeout=600", "-p", "no:cacheprovider", "-q", str(target)],
        cwd=tmp_path,
        env=smoke_env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, f"{source.name} failed at smoke scale:\n{proc.stdout[-6000:]}\n{proc.stderr[-3000:]}"
    assert (tmp_path / "results" / "smoke").is_dir(), "the notebook did not save its claims table"


def test_every_notebook_has_a_jupytext_header_and_a_claims_table():
    assert NOTEBOOKS, "no notebooks found"
    for source in NOTEBOOKS:
        text = source.read_text(encoding="utf-8")
        assert text.startswith("---\njupytext:"), f"{source.name} lacks the jupytext header"
        assert "ClaimsTable(" in text and "table.save()" in text, f"{source.name} does not end with a claims table"
