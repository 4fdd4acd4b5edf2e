"""Figures of chapter 3: densities over the 2-link grid, trial markers, test-error heat maps."""

from __future__ import annotations

import warnings

import numpy as np

from ..plotting import color
from .grid import TEST_ANGLES, TEST_DISTANCES

__all__ = ["FAILED_COLOUR", "grid_image", "mark_trials", "test_heatmap", "curve_band"]

#: failed test cases in :func:`test_heatmap`
FAILED_COLOUR = "#56B4E9"


def grid_image(ax, grid, values, title: str = "", cmap: str = "viridis", vmin=None, vmax=None, colorbar: bool = True):
    """Show ``values`` (m,) over a 2-D grid: joint 0 on the x axis, joint 1 on the y axis."""
    img = grid.as_image(values).T
    (x0, x1), (y0, y1) = (grid.axes[0][[0, -1]], grid.axes[1][[0, -1]])
    im = ax.imshow(img, origin="lower", extent=(x0, x1, y0, y1), aspect="auto", cmap=cmap, vmin=vmin, vmax=vmax,
                   interpolation="nearest")
    ax.set_title(title)
    ax.set_xlabel("joint 0 displacement (rad)")
    ax.set_ylabel("joint 1 displacement (rad)")
    ax.grid(False)
    if colorbar:
        ax.figure.colorbar(im, ax=ax, shrink=0.85)
    return im


def mark_trials(ax, search, upto: int | None = None, size: float = 18) -> None:
    """Mark a 2-D search's trials: circles for successes, crosses for failures."""
    recs = search.records[:upto]
    ok = np.array([r.params for r in recs if r.success]).reshape(-1, 2)
    bad = np.array([r.params for r in recs if not r.success]).reshape(-1, 2)
    ax.scatter(ok[:, 0], ok[:, 1], s=size, facecolors="none", edgecolors="white", linewidths=1.2, label="successful")
    ax.scatter(bad[:, 0], bad[:, 1], s=size, marker="x", c="#D55E00", linewidths=1.2, label="failed")


def test_heatmap(ax, result, title: str = "", vmax: float = 40.0, colorbar: bool = True):
    """Test error per target (angle x distance); failed test cases in sky blue, a colour outside the
    error scale (a dark cell would read as a large error)."""
    err = result.errors.reshape(len(TEST_ANGLES), len(TEST_DISTANCES)).T.copy()
    failed = result.failed.reshape(len(TEST_ANGLES), len(TEST_DISTANCES)).T
    err[failed] = np.nan
    cmap = __import__("matplotlib").colormaps["magma_r"].copy()
    cmap.set_bad(FAILED_COLOUR)
    im = ax.imshow(err, origin="lower", cmap=cmap, vmin=0, vmax=vmax, aspect="auto",
                   extent=(TEST_ANGLES[0] - 2.5, TEST_ANGLES[-1] + 2.5, TEST_DISTANCES[0] - 2.5, TEST_DISTANCES[-1] + 2.5))
    ax.set_xlabel("target angle (deg)")
    ax.set_ylabel("target distance (cm)")
    ax.set_title(title)
    ax.grid(False)
    if colorbar:
        ax.figure.colorbar(im, ax=ax, shrink=0.85, label="error (cm)")
    return im


def curve_band(ax, trials, values, method: str, label: str | None = None) -> None:
    """Median and 25-75 % band over runs: ``values`` is ``(runs, len(trials))``."""
    v = np.asarray(values, dtype=np.float64)
    with warnings.catch_warnings():  # columns where every run is NaN (no test case moved the puck)
        warnings.simplefilter("ignore", RuntimeWarning)
        med = np.nanmedian(v, axis=0)
        lo, hi = np.nanpercentile(v, [25, 75], axis=0)
    ax.plot(trials, med, color=color(method), label=label or method)
    if v.shape[0] > 1:
        ax.fill_between(trials, lo, hi, color=color(method), alpha=0.18, lw=0)
