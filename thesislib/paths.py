"""Where results computed by the notebooks are written.

``THESISLIB_RESULTS`` overrides the folder; by default results go to
``<repository>/_build/results/<scale>/`` so that a smoke run never mixes with a
book-scale run. When ``THESISLIB_RUNS`` points chapter 5 at a folder of command-line
runs, results go to ``<scale>-runs/`` instead, so a build from those runs never
mixes with one that computed its own.
"""

from __future__ import annotations

import os
from pathlib import Path

from . import scale as _scale

REPO_ROOT = Path(__file__).resolve().parent.parent


def results_dir(scale: str | None = None) -> Path:
    """The results folder for ``scale`` (default: the current scale), created if missing."""
    chosen = _scale.current() if scale is None else _scale.validate(scale)
    override = os.environ.get("THESISLIB_RESULTS", "").strip()
    base = Path(override) if override else REPO_ROOT / "_build" / "results"
    path = base / (chosen + ("-runs" if os.environ.get("THESISLIB_RUNS", "").strip() else ""))
    path.mkdir(parents=True, exist_ok=True)
    return path
