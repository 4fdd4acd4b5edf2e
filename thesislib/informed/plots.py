"""Figures of chapter 3: densities over the 2-link grid, trial markers, test-error heat maps.

* :func:`grid_image`, :func:`mark_trials`  a value per movement of a 2-D grid, and a search's trials on it
* :func:`test_heatmap`     the test error per target (angle x distance)
* :func:`curve_band`       median and quartiles over runs of a learning curve
* :func:`striker_figure`   the one-shot striker's arms and one trial (thesis Fig. 3.4)
* :func:`learning_curves_figure`  test error, its spread and failed tests against trials (Figs. 3.6, 3.8)
* :func:`densities_after`, :func:`show_densities_after`  PIDF, UIDF and SIDF after one trial (Fig. 3.3),
  a frame of the chapter's stepper

Nothing in the library imports this module; the chapter notebook does.
"""

from __future__ import annotations

import warnings

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from ..envs.mujoco_pictures import draw_striker
from ..plotting import color, figure
from .grid import TEST_ANGLES, TEST_DISTANCES

__all__ = ["FAILED_COLOUR", "grid_image", "mark_trials", "test_heatmap", "curve_band", "striker_figure",
           "learning_curves_figure", "densities_after", "show_densities_after"]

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
    cmap = matplotlib.colormaps["magma_r"].copy()
    cmap.set_bad(FAILED_COLOUR)
    im = ax.imshow(err, origin="lower", cmap=cmap, vmin=0, vmax=vmax, aspect="auto",
                   extent=(TEST_ANGLES[0] - 2.5, TEST_ANGLES[-1] + 2.5,
                           TEST_DISTANCES[0] - 2.5, TEST_DISTANCES[-1] + 2.5))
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


def striker_figure(sim2, sim5, displacement, outcome, targets):
    """The 2-link and 5-link arms in their start pose, and one 2-link trial with the puck's path and
    the test targets.

    Args:
        sim2, sim5: the 2-link and 5-link :class:`thesislib.envs.StrikerOneShot`.
        displacement: ``(2,)`` the trial's joint displacements.
        outcome: its outcome, run with ``record_path=True``.
        targets: ``(140, 2)`` the test targets (angle in degrees, distance in cm).
    """
    fig, axes = figure(1, 3, width=10, height=3.6)
    draw_striker(axes[0, 0], sim2)
    axes[0, 0].set_title("2 links: start pose")
    draw_striker(axes[0, 1], sim5)
    axes[0, 1].set_title("5 links: start pose")
    draw_striker(axes[0, 2], sim2, displacement=displacement, puck_path=outcome.path, targets=targets, ghost_steps=6)
    axes[0, 2].set_title(f"2-link trial: puck at {outcome.angle:.0f}°, {outcome.distance:.0f} cm\n"
                         "test targets in green")
    return fig


def learning_curves_figure(runs: dict, log_trials: bool = False):
    """Mean and std of the test error and the failed test cases against training trials, median and
    quartiles over the seeds of each method (:func:`curve_band`).

    Args:
        runs: ``{method: [LearningCurve, ...]}``, one curve per seed; each method's curves are cut to
            the shortest of them.
        log_trials: a logarithmic trial axis (the 5-link figure).
    """
    fig, axes = figure(1, 3, width=11, height=3.2, sharex=True)
    for method, curves in runs.items():
        n = min(len(c.results) for c in curves)
        trials = curves[0].trials[:n]
        curve_band(axes[0, 0], trials, [c.mean[:n] for c in curves], method)
        curve_band(axes[0, 1], trials, [c.std[:n] for c in curves], method)
        curve_band(axes[0, 2], trials, [c.failed[:n] for c in curves], method)
    for ax, title in zip(axes[0], ("mean test error (cm)", "std of test error (cm)", "failed test cases")):
        ax.set_title(title)
        ax.set_xlabel("training trials")
        if log_trials:
            ax.set_xscale("log")
    axes[0, 0].legend()
    return fig


def densities_after(trial: int, *, frames, grid, search):
    """PIDF, UIDF and SIDF over a 2-D grid after ``trial`` trials, with the trials so far marked.

    Args:
        trial: 1-based trial count.
        frames: ``[(pidf, uidf, sidf), ...]``, three ``(m,)`` densities after each trial of ``search``.
        grid: the :class:`thesislib.informed.ParameterGrid` they are over.
        search: the :class:`thesislib.informed.Search` that made the trials.
    """
    pidf, uidf, sidf = frames[trial - 1]
    fig, axes = figure(1, 3, height=2.9, sharey=True)
    for ax, values, title in zip(axes[0], (pidf, uidf, sidf), ("PIDF", "UIDF", "SIDF")):
        im = grid_image(ax, grid, values, title, vmin=0, vmax=1, colorbar=False)
        mark_trials(ax, search, upto=trial, size=12)
        if ax is not axes[0, 0]:
            ax.set_ylabel("")
    fig.colorbar(im, ax=axes[0].tolist(), shrink=0.85, label="density (0–1)")
    fig.suptitle(f"after trial {trial}: circles moved the puck, crosses failed")
    return fig


def show_densities_after(trial: int, *, frames, grid, search) -> None:
    """Draw and show :func:`densities_after` (what the live widget calls on every change)."""
    densities_after(trial, frames=frames, grid=grid, search=search)
    plt.show()
