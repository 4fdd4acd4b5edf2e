"""One visual style for every figure in the book.

Call :func:`apply_style` once at the top of a notebook; use :func:`color` so a
method or kernel has the same colour in every chapter.
"""

from __future__ import annotations

import matplotlib as mpl
import numpy as np
import matplotlib.pyplot as plt

__all__ = ["PALETTE", "apply_style", "color", "figure", "plot_posterior", "draw_to_array"]

#: Colour-blind-safe palette (Okabe & Ito 2008), in the order colours are handed out.
PALETTE = ("#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#F0E442", "#000000")

_FIXED = {
    # kernels (chapter 2)
    "se": PALETTE[0],
    "matern12": PALETTE[5],
    "matern32": PALETTE[3],
    "matern52": PALETTE[2],
    "rq": PALETTE[1],
    "periodic": PALETTE[4],
    # search methods (chapters 3 and 5)
    "informed": PALETTE[0],
    "random": PALETTE[7],
    "uidf": PALETTE[1],
    "entropy": PALETTE[5],
    "bo": PALETTE[3],
}
_assigned: dict[str, str] = {}


def color(name: str) -> str:
    """The colour of ``name`` (kernel or method); unknown names get the next free colour."""
    key = str(name).lower()
    if key in _FIXED:
        return _FIXED[key]
    if key not in _assigned:
        _assigned[key] = PALETTE[len(_assigned) % len(PALETTE)]
    return _assigned[key]


def apply_style() -> None:
    """Set the book's matplotlib defaults (sizes for a ~700 px wide HTML column)."""
    mpl.rcParams.update(
        {
            "figure.dpi": 100,
            "savefig.dpi": 120,
            "figure.figsize": (7.0, 3.6),
            "figure.constrained_layout.use": True,
            "axes.prop_cycle": mpl.cycler(color=list(PALETTE)),
            "axes.spines.top": False,
            "axes.spines.right": False,
            "axes.grid": True,
            "grid.alpha": 0.25,
            "axes.titlesize": 10,
            "axes.labelsize": 9,
            "xtick.labelsize": 8,
            "ytick.labelsize": 8,
            "legend.fontsize": 8,
            "legend.frameon": False,
            "image.cmap": "viridis",
            "lines.linewidth": 1.5,
        }
    )


def figure(nrows: int = 1, ncols: int = 1, width: float = 7.0, height: float | None = None, **kwargs):
    """``plt.subplots`` with the book's sizes: ``height`` defaults to a row height of 2.6 in."""
    if height is None:
        height = 2.6 * nrows + 0.4
    return plt.subplots(nrows, ncols, figsize=(width, height), squeeze=False, **kwargs)


def plot_posterior(ax, x, posterior, X=None, y=None, truth=None, samples=None, label: str = "posterior mean", c=None):
    """Draw a 1-D GP posterior on ``ax``: mean, a +-2 std band, optional data, truth and samples.

    Args:
        x: ``(m,)`` test inputs, sorted.
        posterior: a :class:`thesislib.gp.Posterior` at ``x``.
        X, y: ``(n,)`` training inputs and targets to mark.
        truth: ``(m,)`` the true function at ``x``.
        samples: ``(k, m)`` posterior sample paths.
    """
    c = c or PALETTE[0]
    x = np.asarray(x).reshape(-1)
    std = posterior.std
    ax.fill_between(x, posterior.mean - 2 * std, posterior.mean + 2 * std, color=c, alpha=0.18, lw=0, label="mean ± 2 std")
    if samples is not None:
        for s in np.atleast_2d(samples):
            ax.plot(x, s, color=c, lw=0.6, alpha=0.5)
    if truth is not None:
        ax.plot(x, truth, color="0.35", ls="--", lw=1.0, label="true function")
    ax.plot(x, posterior.mean, color=c, label=label)
    if X is not None and y is not None:
        ax.plot(np.asarray(X).reshape(-1), np.asarray(y).reshape(-1), "o", color="k", ms=4, label="observations")
    return ax


def draw_to_array(draw, width: int, height: int) -> np.ndarray:
    """Call ``draw(ax)`` on a full-bleed axis of a ``width`` x ``height`` pixel figure and return
    the picture as an ``(height, width, 3)`` uint8 array (no display needed)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width / 100, height / 100), dpi=100, layout="none")
    canvas = FigureCanvasAgg(fig)
    draw(fig.add_axes((0, 0, 1, 1)))
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()
