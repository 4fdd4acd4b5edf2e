"""Shared fixtures: the repository root and a clean smoke-scale environment."""

from __future__ import annotations

import thesislib  # noqa: F401  (first: the numeric pins, before numpy and torch load; thesislib.dispatch)

# isort: split
import os
from pathlib import Path

import pytest

from thesislib.paths import REPO_ROOT

REPO = REPO_ROOT


@pytest.fixture
def repo() -> Path:
    return REPO


@pytest.fixture
def smoke_env(tmp_path) -> dict:
    """Environment for subprocesses: smoke scale, results into a temporary folder."""
    env = dict(os.environ)
    env["THESISLIB_SCALE"] = "smoke"
    env["THESISLIB_RESULTS"] = str(tmp_path / "results")
    env.setdefault("MPLBACKEND", "Agg")
    return env
