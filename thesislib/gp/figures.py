"""Figures of the background chapter (thesis chapter 2, §2.2.3.2): kernels, priors and posteriors.

Each function draws one of the chapter's figures from numbers the notebook has
already computed and returns the matplotlib figure (the notebook shows it). The
ones that draw or fit a GP themselves (:func:`prior_samples_figure`,
:func:`lengthscale_noise_figure`, :func:`explorer_figure`) do so only for the
picture, with generators named after the seed they are given, so a figure is the
same on every run; none of the chapter's claims reads their numbers.

* :func:`example_truth`          the 1-D example function the posterior figures observe
* :func:`covariance_figure`      Fig. 2.5: kernel matrices on one colour scale
* :func:`prior_samples_figure`   functions drawn from several GP priors (eq. 2.15)
* :func:`rice_figure`            zero up-crossings against Rice's formula
* :func:`lengthscale_noise_figure`  one data set under several lengthscales and noise levels (eq. 2.17)
* :func:`design_figure`          uncertainty sampling against random designs on a 2-D grid
* :func:`explorer_figure`, :func:`show_explorer`  the kernel explorer (frames and live widget)

Nothing in the library imports this module; the chapter notebook does.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ..plotting import color, figure, plot_posterior
from ..seeding import make_rng
from .kernels import make_kernel
from .posterior import ExactGP, sample_prior

__all__ = ["example_truth", "covariance_figure", "prior_samples_figure", "rice_figure", "lengthscale_noise_figure",
           "design_figure", "explorer_figure", "show_explorer"]


def example_truth(x):
    """The chapter's 1-D example function, ``sin(2 pi 1.3 x) + x / 2``, at ``x`` (any shape)."""
    return np.sin(2 * np.pi * 1.3 * x) + 0.5 * x


#: the most points a side a covariance matrix is drawn with (about a panel's width in pixels at the column's size)
SHOWN_POINTS = 250


def covariance_figure(matrices: dict):
    """Fig. 2.5: one heat map per kernel matrix over evenly spaced points on [0, 1], colours 0..1.

    Args:
        matrices: ``{title: (m, m) kernel matrix}``, drawn left to right; a matrix of more than
            :data:`SHOWN_POINTS` points a side is drawn at every k-th point (a panel has fewer pixels than
            the thesis' 1000 points, and the full matrix made the picture a 600 kB file).
    """
    cols = 2  # two per row: four titles side by side would run into each other at the column's width
    rows = -(-len(matrices) // cols)
    fig, axes = figure(rows, cols, height=2.7 * rows + 0.3)
    for ax, (name, K) in zip(axes.flat, matrices.items()):
        step = -(-len(K) // SHOWN_POINTS)
        im = ax.imshow(np.asarray(K)[::step, ::step], extent=(0, 1, 1, 0), vmin=0, vmax=1, interpolation="nearest")
        ax.set_title(name)
        ax.set_xlabel("x'")
        ax.set_ylabel("x")
        ax.grid(False)
    for ax in list(axes.flat)[len(matrices):]:
        ax.set_visible(False)
    fig.colorbar(im, ax=axes.ravel().tolist(), shrink=0.8, label="k(x, x')")
    return fig


def prior_samples_figure(kernels: dict, titles: dict, x, seed: int, n_paths: int = 3):
    """Functions drawn from GP priors (eq. 2.15), one panel per kernel on a 2 x 3 grid.

    Args:
        kernels: ``{name: kernel}``; ``name`` picks the colour (:func:`thesislib.plotting.color`)
            and the generator, ``make_rng(seed, "prior", name)``.
        titles: ``{name: panel title}``; the kernel's lengthscale is added to it.
        x: ``(m,)`` points to draw the functions at.
        n_paths: functions per panel.
    """
    fig, axes = figure(2, 3, width=10, height=4.8, sharex=True, sharey=True)
    for ax, (name, k) in zip(axes.flat, kernels.items()):
        paths = sample_prior(k, x, n_paths, make_rng(seed, "prior", name))
        for path in paths:
            ax.plot(x, path, color=color(name), lw=1.0)
        ax.set_title(f"{titles[name]}, σl = {k.sigma_l:g}")
    for ax in axes[-1]:
        ax.set_xlabel("x")
    return fig


def rice_figure(lengthscales, rice_rows, n_paths: int):
    """Zero up-crossings on [0, 1] against 1/σl: Rice's formula (eq. ``eq-rice``) and the measured means.

    Args:
        lengthscales: ``(L,)`` the lengthscales σl.
        rice_rows: ``(L, 4)`` per lengthscale: σl, Rice's rate, measured mean, its standard error.
        n_paths: sampled paths per lengthscale (for the legend).
    """
    fig, axes = figure(1, 1, width=5.0, height=3.2)
    ax = axes[0, 0]
    ax.plot(1 / lengthscales, rice_rows[:, 1], "-", color="0.4", label="Rice's formula, 1/(2π σl)")
    ax.errorbar(1 / lengthscales, rice_rows[:, 2], yerr=2 * rice_rows[:, 3], fmt="o", color=color("se"),
                label=f"measured, mean ± 2 s.e. over {n_paths} paths")
    ax.set_xlabel("1 / σl")
    ax.set_ylabel("zero up-crossings on [0, 1]")
    ax.legend()
    return fig


def lengthscale_noise_figure(X, y, x, lengthscales, noises, kernel: str = "matern52"):
    """The posterior (eq. 2.17) of one data set under each lengthscale (columns) and noise variance (rows).

    Args:
        X, y: ``(n,)`` the observations.
        x: ``(m,)`` test points, sorted.
        lengthscales: σl of the columns; ``noises``: noise variances of the rows.
    """
    fig, axes = figure(len(noises), len(lengthscales), width=10, height=5.0, sharex=True, sharey=True)
    for i, nv in enumerate(noises):
        for j, sl in enumerate(lengthscales):
            k = make_kernel(kernel, sigma_l=sl)
            post = ExactGP(k, noise=nv).fit(X, y).predict(x)
            plot_posterior(axes[i, j], x, post, X, y, c=color(kernel))
            axes[i, j].set_title(f"σl = {sl:g}, noise variance {nv:g}")
            axes[i, j].set_ylim(-3, 3)
    for ax in axes[-1]:
        ax.set_xlabel("x")
    return fig


def design_figure(grid, order_uncertain, random_orders, curve_uncertain, curves_random):
    """Uncertainty sampling on a 2-D grid: the max-variance picks, one random design's picks, and the
    mean posterior std over the grid as trials accumulate (random: median and quartiles over designs).

    Args:
        grid: ``(g, 2)`` the grid points.
        order_uncertain: ``(T,)`` grid indices picked by maximum variance, in order.
        random_orders: ``(R, T)`` grid indices of the random designs (the first is drawn).
        curve_uncertain: ``(T + 1,)`` mean posterior std after 0..T max-variance picks.
        curves_random: ``(R, T + 1)`` the same for each random design.
    """
    n_trials = len(order_uncertain)
    fig, axes = figure(1, 3, width=10, height=3.2)
    axes[0, 0].plot(grid[order_uncertain, 0], grid[order_uncertain, 1], "o", ms=4, color=color("uidf"))
    axes[0, 0].set_title(f"max-variance picks ({n_trials})")
    axes[0, 1].plot(grid[random_orders[0], 0], grid[random_orders[0], 1], "o", ms=4, color=color("random"))
    axes[0, 1].set_title(f"random picks ({n_trials})")
    for ax in axes[0, :2]:
        ax.set_xlabel("x₁")
        ax.set_ylabel("x₂")
        ax.set_aspect("equal")
        ax.set_xlim(-0.05, 1.05)
        ax.set_ylim(-0.05, 1.05)
    trials = np.arange(n_trials + 1)
    axes[0, 2].plot(trials, curve_uncertain, color=color("uidf"), label="max variance")
    med, lo, hi = np.percentile(curves_random, [50, 25, 75], axis=0)
    axes[0, 2].plot(trials, med, color=color("random"), label=f"random (median of {len(curves_random)})")
    axes[0, 2].fill_between(trials, lo, hi, color=color("random"), alpha=0.15, lw=0)
    axes[0, 2].set_xlabel("trials")
    axes[0, 2].set_ylabel("mean posterior std over the grid")
    axes[0, 2].legend()
    return fig


def explorer_figure(kernel: str = "matern52", sigma_l: float = 0.15, noise: float = 1e-3, n_points: int = 7, *,
                    x, seed: int):
    """The posterior of a GP with the chosen kernel on the first ``n_points`` of a fixed data set.

    The data set is 20 noisy observations of :func:`example_truth` at uniform inputs on [0, 1], drawn
    from ``make_rng(seed, "explorer")``, so every frame of the explorer observes the same points.

    Args:
        x: ``(m,)`` test points, sorted.
    """
    rng = make_rng(seed, "explorer")
    X_all = rng.uniform(0.0, 1.0, 20)
    y_all = example_truth(X_all) + np.sqrt(noise) * rng.standard_normal(20)
    extra = {"period": 0.5} if kernel == "periodic" else {}
    gp = ExactGP(make_kernel(kernel, sigma_l=sigma_l, **extra), noise=noise).fit(X_all[:n_points], y_all[:n_points])
    fig, axes = figure(1, 1, height=2.8)
    plot_posterior(axes[0, 0], x, gp.predict(x), X_all[:n_points], y_all[:n_points], truth=example_truth(x),
                   c=color(kernel))
    axes[0, 0].set_title(f"{kernel}, σl = {sigma_l:g}, noise variance {noise:g}, {n_points} points")
    axes[0, 0].set_xlabel("x")
    axes[0, 0].set_ylabel("f(x)")
    axes[0, 0].set_ylim(-3, 3)
    axes[0, 0].legend(loc="lower left", ncols=2)
    return fig


def show_explorer(kernel: str = "matern52", sigma_l: float = 0.15, noise: float = 1e-3, n_points: int = 7, *,
                  x, seed: int) -> None:
    """Draw and show :func:`explorer_figure` (what the live widget calls on every change)."""
    explorer_figure(kernel, sigma_l, noise, n_points, x=x, seed=seed)
    plt.show()
