"""Chapter 5's report (Policy Manifold Search): picking runs, summarising them, drawing the figures,
and the claims rows of the core comparison.

The notebook makes (or reads, from ``THESISLIB_RUNS``) the runs of
:func:`thesislib.qd.studies.chapter5.chapter5_jobs`, each a summary of
:func:`thesislib.qd.io.runs.summarise`: a dict with ``env``, ``method``, ``variant``, ``seed``,
the per-iteration ``log`` (dicts with ``evaluations``, ``coverage``, ``mixing_ratio``,
``fitness_mean``, ``fitness_min``, ``fitness_sum``, ``size``), the final archive (``cells``,
``fitness``), the ``reconstruction`` history of the autoencoder and the ``timing``. This module
holds what the notebook does with them:

* picking runs: :class:`Chapter5Runs` (the core comparison's seeds, the one-seed small runs),
  :func:`plan_evaluations`
* summaries: :func:`final_coverage`, :func:`median`, :func:`quartile_text`, :func:`median_per_loop`,
  :func:`reconstruction_by_loop`, :func:`qd_logs`, :func:`qd_score_curve`,
  :func:`split_precomputed`, :func:`precomputed_summary`
* figures (each returns the matplotlib figure): :func:`steps_figure` (Fig. 5.5),
  :func:`coverage_figure` (Fig. 5.3), :func:`reconstruction_figure`, :func:`all_methods_figure`,
  :func:`sweep_figure`, :func:`mixing_figure` (Fig. 5.4), :func:`mixed_figure` (Fig. 5.7),
  :func:`archives_figure` (Fig. 5.6; maps by :func:`archive_map`), :func:`archive_frame`,
  :func:`elite_frame` (the gallery of found behaviours), :func:`quality_figure` (Fig. 5.8),
  :func:`precomputed_figure`; :func:`plot_band` draws one curve of them
* claims: :func:`coverage_rows` (A1, §5.3.3.1, A4), :func:`quality_rows` (Fig. 5.8) and
  :func:`core_rows` (both), for the book's runs and for precomputed ones

Nothing in the library imports this module; the chapter notebook does.
"""

from __future__ import annotations

import numpy as np

from ... import claims
from ...evaluation.pictures import draw_strip
from ...plotting import color, failed_cmap, figure, linestyle
from ..methods.registry import display_name
from .stats import curve, mann_whitney, quartiles

__all__ = ["PCT", "Chapter5Runs", "plan_evaluations", "final_coverage", "median", "quartile_text", "median_per_loop",
           "plot_band", "steps_figure", "coverage_figure", "reconstruction_by_loop", "reconstruction_figure",
           "all_methods_figure", "sweep_figure", "mixing_figure", "mixed_figure", "archives_figure", "archive_frame",
           "archive_map", "archives_text", "elite_frame",
           "qd_logs", "qd_score_curve", "quality_figure", "split_precomputed", "precomputed_summary",
           "precomputed_figure", "fitness_trend", "coverage_rows", "quality_rows", "core_rows",
           "THESIS_LATENT_VS_ISO_P", "LATENT_METHODS", "STRIKERS", "SIMILAR", "THESIS_EVALUATIONS"]

#: how the coverage claims print their numbers (percent, two decimals)
PCT = dict(unit=" %", fmt=".2f")


# ---- picking runs ----

class Chapter5Runs:
    """The runs of chapter 5, picked by task, method, variant and seed.

    Args:
        results: the run summaries (``env``, ``method``, ``variant``, ``seed``, ...).
        seeds: the core comparison's seeds (``range(plan.seeds)``).
        run_scale: the scale the runs were made at; below ``full`` the one-seed small-budget runs
            have seed :data:`~thesislib.qd.studies.chapter5.SMALL_SEED`.
        small_seed: that seed.
    """

    def __init__(self, results, seeds, run_scale: str, small_seed: int):
        self.results = results
        self.seeds = seeds
        self.run_scale = run_scale
        self.small_seed = small_seed

    def of(self, env: str, method: str, variant: str = "", seeds=None) -> list[dict]:
        """The runs of ``method`` on ``env`` (its defaults, or a variant such as "ucb" or "sigma0.1"), by seed."""
        rs = [r for r in self.results if r["env"] == env and r["method"] == method and r["variant"] == variant]
        return sorted((r for r in rs if seeds is None or r["seed"] in seeds), key=lambda r: r["seed"])

    def core(self, env: str, method: str) -> list[dict]:
        """The core comparison's runs of ``method`` on ``env``, by seed."""
        return self.of(env, method, seeds=self.seeds)

    def small(self, env: str, method: str, variant: str = "") -> list[dict]:
        """The one-seed, small-budget run (seed ``small_seed`` at the smaller scales; at ``full`` the
        lowest seed), as a list of one."""
        rs = self.of(env, method, variant, seeds=None if self.run_scale == "full" else {self.small_seed})
        return rs[:1]


def plan_evaluations(jobs) -> int:
    """Evaluations of a job list ``[(RunConfig, loops), ...]``: the initial policies and every loop's batches."""
    return sum(c.n_init + c.batch_size * c.iterations_per_loop * n for c, n in jobs)


# ---- summaries ----

def final_coverage(rs) -> list[float]:
    """Final coverage (%) of each run."""
    return [100 * r["log"][-1]["coverage"] for r in rs]


def median(vals) -> float:
    return float(np.median(vals))


def quartile_text(vals) -> str:
    """``median % (25th–75th percentile)``."""
    lo, med, hi = np.percentile(vals, [25, 50, 75])
    return f"{med:.2f} % ({lo:.2f}–{hi:.2f})"


def median_per_loop(series) -> list:
    """The median over runs of a per-loop series (each run's list), over the loops every run has;
    empty if there are no runs or a run has no values."""
    return [np.median([x[i] for x in series]) for i in range(min(map(len, series)))] if series and all(series) else []


def reconstruction_by_loop(rs) -> dict:
    """The autoencoder's reconstruction of the elites per loop, median over the runs ``rs``.

    Returns ``{"loops": [...], "after": (L,), "before": (L,), "epochs": [...]}``: the median relative error
    ‖θ − f_D(f_E(θ))‖ / ‖θ‖ after each training and just before it (the previous loop's model on the
    new elites), and the median number of epochs each training took.
    """
    rows = [r["reconstruction"] for r in rs]
    loops = [h["loop"] for h in rows[0]]
    after = np.median([[h["relative_error_median"] for h in rr] for rr in rows], axis=0)
    before = np.median([[h["relative_error_before_median"] for h in rr] for rr in rows], axis=0)
    epochs = [int(np.median([rr[i]["epochs"] for rr in rows])) for i in range(len(loops))]
    return {"loops": loops, "after": after, "before": before, "epochs": epochs}


def qd_logs(rs, offset: float) -> list[list[dict]]:
    """Each run's QD score per logged iteration: the elites' fitness sum, each shifted by ``-offset``
    (the lowest fitness any run of the task logged), so every elite adds a non-negative amount."""
    return [[{"evaluations": e["evaluations"], "qd": e["fitness_sum"] - e["size"] * offset} for e in r["log"]]
            for r in rs]


def qd_score_curve(rs, offset: float):
    """``(evaluations (T,), median (T,), 25th (T,), 75th (T,))`` of the QD score over the runs ``rs``."""
    grid, vals = curve(qd_logs(rs, offset), key="qd")
    return (grid, *quartiles(vals))


def split_precomputed(pre_runs, methods, main: dict | None = None) -> tuple[list, list, dict]:
    """A precomputed file's runs by task and method: ``(envs, methods present, {(env, method): runs of
    the method's main line})``, methods in the order of ``methods``. The main line is the method's
    defaults (variant ``""``), or the variant ``main`` names for it (a study whose every run carries a
    label, :func:`~thesislib.qd.studies.chapter5.main_variants`)."""
    main = main or {}
    line = lambda r: r["variant"] == main.get(r["method"], "")  # noqa: E731
    envs_p = sorted({r["env"] for r in pre_runs})
    methods_p = [m for m in methods if any(r["method"] == m and line(r) for r in pre_runs)]
    return envs_p, methods_p, {(env, m): [r for r in pre_runs if r["env"] == env and r["method"] == m and line(r)]
                               for env in envs_p for m in methods_p}


def precomputed_summary(runs_p: dict, envs_p, methods_p) -> tuple[dict, dict, dict]:
    """``(final coverages, quality, trends)`` of precomputed runs: ``{(env, m): [final coverage (%) per run]}``,
    ``{(env, m): (median final average fitness, median final QD score)}``, the QD score shifted by the
    lowest fitness any run of the task logged, and ``{(env, m): fitness_trend(runs)}``."""
    final_p = {k: final_coverage(rs) for k, rs in runs_p.items()}
    quality_p = {}
    for env in envs_p:
        offset = min(e["fitness_min"] for m in methods_p for r in runs_p[(env, m)] for e in r["log"])
        for m in methods_p:
            last = [r["log"][-1] for r in runs_p[(env, m)]]
            quality_p[(env, m)] = (median([e["fitness_mean"] for e in last]),
                                   median([e["fitness_sum"] - e["size"] * offset for e in last]))
    trend_p = {k: fitness_trend(rs) for k, rs in runs_p.items()}
    return final_p, quality_p, trend_p


# ---- figures ----

def plot_band(ax, rs, label, key="coverage", factor=100.0, **kw):
    """Median and 25-75 % band over seeds of a logged quantity against evaluations."""
    start = 1 if key == "mixing_ratio" else 0  # the initial random batch has no mixing ratio
    grid, vals = curve([r["log"][start:] for r in rs], key=key)
    med, lo, hi = quartiles(factor * vals)
    ax.plot(grid, med, label=label, color=color(label), ls=kw.get("ls", linestyle(label)), lw=kw.get("lw", 1.5))
    if len(rs) > 1:
        ax.fill_between(grid, lo, hi, color=color(label), alpha=0.15, lw=0)


def steps_figure(X, children: dict, parent, spreads: dict):
    """Fig. 5.5: the children of one parent from each latent mutation, in the plane of the collection's
    two main principal directions.

    Args:
        X: ``(N, P)`` the collection.
        children: ``{kind: (K, P) decoded children}``, one panel each (four).
        parent: ``(1, P)`` the decoded parent.
        spreads: ``{kind: rms decoded step}``, for the titles.
    """
    mu = X.mean(axis=0)
    _, _, Vt = np.linalg.svd(X - mu, full_matrices=False)
    fig, axes = figure(2, 2, height=5.6, sharex=True, sharey=True)
    for ax, (kind, kids) in zip(axes.ravel(), children.items()):
        ax.scatter(*((X - mu) @ Vt[:2].T).T, s=5, color="0.75", label="collection")
        ax.scatter(*((kids - mu) @ Vt[:2].T).T, s=5, color=color("informed"), label="children")
        ax.scatter(*((parent - mu) @ Vt[:2].T).T, s=40, marker="*", color="k", label="parent")
        ax.set_title(f"{kind}: rms step {spreads[kind]:.2f}")
    for ax in axes[1]:
        ax.set_xlabel("principal direction 1")
    for ax in axes[:, 0]:
        ax.set_ylabel("principal direction 2")
    axes[0, 0].legend()
    return fig


def coverage_figure(runs: Chapter5Runs, plan, envs, methods):
    """Fig. 5.3: coverage (top) and PoMS's share of parameter-space children (bottom) against evaluations
    in the core comparison, median and quartiles over the seeds; dotted verticals: retraining."""
    fig, axes = figure(2, len(envs), height=5.6, sharex="col")
    for col, env in enumerate(envs):
        for m in methods:
            plot_band(axes[0, col], runs.core(env, m), m)
        for m in ("poms", "poms-pinv"):
            plot_band(axes[1, col], runs.core(env, m), m, key="mixing_ratio", factor=1.0)
        st = next(s for s in plan.studies if s.name.startswith("core-") and env in s.envs).budget
        for k in range(1, st.loops):
            for ax in axes[:, col]:
                ax.axvline(st.n_init + k * st.batch_size * st.iterations_per_loop, color="0.6", ls=":", lw=1)
        axes[0, col].set_title(f"{env} ({len(runs.core(env, 'poms'))} seeds)")
        axes[0, col].set_ylabel("coverage (%)" if col == 0 else "")
        axes[1, col].set_ylim(-0.05, 1.05)
        axes[1, col].set_xlabel("evaluations")
        axes[1, col].set_ylabel("parameter-space share" if col == 0 else "")
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="outside lower center", ncols=4)
    return fig


def reconstruction_figure(recon: dict, envs, methods):
    """The median relative reconstruction error per loop after training (solid) and before it (dashed).

    Args:
        recon: ``{(env, method): reconstruction_by_loop(...)}``.
    """
    fig, axes = figure(1, len(envs), height=3.0, sharey=True)
    for col, env in enumerate(envs):
        for m in methods:
            loops, after, before = recon[(env, m)]["loops"], recon[(env, m)]["after"], recon[(env, m)]["before"]
            axes[0, col].plot(loops, after, marker="o", color=color(m), label=m)
            axes[0, col].plot(loops[1:], before[1:], marker="o", ls="--", color=color(m))
        axes[0, col].set_yscale("log")
        axes[0, col].set_title(env)
        axes[0, col].set_xlabel("loop (0: the initial collection)")
        axes[0, col].set_xticks(loops)
    axes[0, 0].set_ylabel("relative error (median)")
    axes[0, 0].legend()
    return fig


def all_methods_figure(runs: Chapter5Runs, envs, core_envs, methods):
    """Coverage of the one-seed small-budget runs: every method in ``methods`` on the ``core_envs``, PoMS
    and MAPE-Iso on the other ``envs`` (one panel per task, at most four)."""
    fig, axes = figure(2, 2, height=5.6)
    for ax, env in zip(axes.ravel(), envs):
        for m in (methods if env in core_envs else ("poms", "mape-iso")):
            plot_band(ax, runs.small(env, m), m)
        ax.set_title(env)
        ax.set_xlabel("evaluations")
        ax.set_ylabel("coverage (%)")
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="outside lower center", ncols=5)
    return fig


def sweep_figure(sigma: float, factors, sweep: dict, variance_coverage: float):
    """Final coverage against Σθ = ``sigma`` times each factor for ``poms`` and ``poms-pinv``
    (``sweep[(method, factor)]``), and PoMS with Σθ read as a variance (a cross at ``sigma``)."""
    fig, axes = figure(1, 1, width=4.6, height=3.0)
    for m in ("poms", "poms-pinv"):
        axes[0, 0].plot([sigma * f for f in factors], [sweep[(m, f)] for f in factors], marker="o", color=color(m),
                        label=m)
    axes[0, 0].plot([sigma], [variance_coverage], marker="x", ms=9, ls="", color=color("poms"),
                    label="poms, Σθ as a variance")
    axes[0, 0].set_xscale("log")
    axes[0, 0].set_xlabel("σθ")
    axes[0, 0].set_ylabel("final coverage (%)")
    axes[0, 0].legend()
    return fig


def mixing_figure(mix_runs: dict, envs, mixings):
    """Fig. 5.4: PoMS's coverage (top) and share of parameter-space children (bottom) for each mixing
    strategy (``mix_runs[(env, mixing)]``)."""
    fig, axes = figure(2, len(envs), width=5.5 * len(envs) if len(envs) < 3 else 12, height=5.0, sharex="col")
    for col, env in enumerate(envs):
        for mx in mixings:
            rs = mix_runs[(env, mx)]
            plot_band(axes[0, col], rs, mx)
            plot_band(axes[1, col], rs, mx, key="mixing_ratio", factor=1.0)
        axes[0, col].set_title(f"PoMS on {env}")
        axes[0, col].set_ylabel("coverage (%)" if col == 0 else "")
        axes[1, col].set_ylabel("parameter-space share" if col == 0 else "")
        axes[1, col].set_xlabel("evaluations")
    axes[0, 0].legend()
    return fig


def mixed_figure(mixed_runs, normal_runs: dict, envs):
    """Fig. 5.7: coverage and share of parameter-space children of PoMS and PoMS-PCA on the mixed-scale
    tasks ``envs`` (``mixed_runs(env, method)``), with PoMS on the normal task dashed (``normal_runs[env]``)."""
    fig, axes = figure(1, 2 * len(envs), width=11, height=3.2)
    for k, env in enumerate(envs):
        ax_cov, ax_mix = axes[0, 2 * k], axes[0, 2 * k + 1]
        for m in ("poms", "poms-pca"):
            plot_band(ax_cov, mixed_runs(env, m), m)
            plot_band(ax_mix, mixed_runs(env, m), m, key="mixing_ratio", factor=1.0)
        grid, vals = curve([r["log"] for r in normal_runs[env]])
        ax_cov.plot(grid, np.nanmedian(100 * vals, axis=0), ls="--", color=color("poms"),
                    label=f"poms on {env.removesuffix('-mixed')}")
        ax_cov.set_title(f"{env}: coverage (%)")
        ax_mix.set_title(f"{env}: parameter-space share")
        ax_mix.set_ylim(-0.05, 1.05)
        for ax in (ax_cov, ax_mix):
            ax.set_xlabel("evaluations")
        ax_cov.legend()
    return fig


def _map_axes(grid, x: int | None, y: int | None) -> tuple[int, int]:
    """The descriptor dimensions a map draws across and up: by default the last continuous one across,
    the one before it up."""
    cont = [i for i, lo in enumerate(grid.lows) if lo is not None]
    if len(cont) < 2 and (x is None or y is None):
        raise ValueError(f"a map needs two continuous descriptor dimensions; {grid.names} has {len(cont)}")
    return (cont[-1] if x is None else x), (cont[-2] if y is None else y)


def archive_map(grid, cells, fitness, x: int | None = None, y: int | None = None):
    """A final archive as a picture over two descriptor dimensions, in the descriptors' units.

    Args:
        grid: the task's :class:`~thesislib.envs.descriptors.GridDescriptor`.
        cells: ``(n,)`` the elites' flat cells; fitness: ``(n,)`` their fitness.
        x, y: the dimensions drawn across and up (default: :func:`_map_axes`).

    Returns:
        ``(image (bins[y], bins[x]), extent [x_lo, x_hi, y_lo, y_hi], what)``: on a 2-D grid each
        pixel is its elite's fitness (NaN: empty), ``what`` = ``"fitness"``; on a larger grid each pixel
        counts the filled cells over the other dimensions (NaN: none), ``what`` names them.
    """
    x, y = _map_axes(grid, x, y)
    coords = np.unravel_index(np.asarray(cells, dtype=np.int64), grid.shape)
    img = np.full((grid.bins[y], grid.bins[x]), np.nan)
    if len(grid.bins) == 2:
        img[coords[y], coords[x]] = np.asarray(fitness, dtype=np.float64)
        what = "fitness"
    else:
        counts = np.zeros_like(img)
        np.add.at(counts, (coords[y], coords[x]), 1.0)
        img = np.where(counts > 0, counts, np.nan)
        what = "cells filled over " + ", ".join(n for i, n in enumerate(grid.names) if i not in (x, y))
    extent = [grid.lows[x], grid.highs[x], grid.lows[y], grid.highs[y]]
    return img, extent, what


def _top(grid, cells, y: int) -> float:
    """The upper edge, in ``grid.names[y]``'s units, of the highest filled row of ``cells`` plus two rows
    (a map is cut there: the Kicker's ball rarely flies higher than a third of its range)."""
    rows = np.unravel_index(np.asarray(cells, dtype=np.int64), grid.shape)[y]
    top = min(int(rows.max()) + 2, grid.bins[y]) if rows.size else grid.bins[y]
    top = max(top, min(5, grid.bins[y]))
    return grid.lows[y] + (grid.highs[y] - grid.lows[y]) * top / grid.bins[y]


def _draw_map(ax, grid, run, vmin, vmax, y_top=None, cmap=None):
    img, extent, what = archive_map(grid, run["cells"], run["fitness"])
    im = ax.imshow(img, origin="lower", aspect="auto", extent=extent, interpolation="nearest",
                   cmap=cmap or failed_cmap("viridis", "white"), vmin=vmin, vmax=vmax)
    x, y = _map_axes(grid, None, None)
    ax.set_xlabel(grid.names[x])
    ax.set_ylabel(grid.names[y])
    if y_top is not None:
        ax.set_ylim(extent[2], y_top)
    ax.grid(False)
    return im, what


def archives_figure(shown: dict, grids: dict, title: str = ""):
    """Fig. 5.6: final archives side by side, one row per task and one column per method, in the
    descriptors' units, empty cells white, each row on one colour scale (fitness on a 2-D grid, the
    count of filled cells over the other dimensions on a larger one: :func:`archive_map`).

    Args:
        shown: ``{(env, method): run}``, each run with its archive's ``cells`` and ``fitness``.
        grids: ``{env: GridDescriptor}``.
        title: the figure's title (e.g. "kicker-5x, 100,500 evaluations").
    """
    envs = list(dict.fromkeys(e for e, _ in shown))
    methods = list(dict.fromkeys(m for _, m in shown))
    fig, axes = figure(len(envs), len(methods), width=11, height=2.6 * len(envs) + 0.6, sharey="row")
    for row, env in enumerate(envs):
        grid = grids[env]
        runs = [shown[(env, m)] for m in methods if (env, m) in shown]
        imgs = [archive_map(grid, r["cells"], r["fitness"])[0] for r in runs]
        vmin = float(np.nanmin([np.nanmin(i) for i in imgs if np.isfinite(i).any()] or [0.0]))
        vmax = float(np.nanmax([np.nanmax(i) for i in imgs if np.isfinite(i).any()] or [1.0]))
        _, y = _map_axes(grid, None, None)
        y_top = max(_top(grid, r["cells"], y) for r in runs)
        im, what = None, ""
        for col, m in enumerate(methods):
            ax = axes[row, col]
            if (env, m) not in shown:
                ax.set_axis_off()
                continue
            r = shown[(env, m)]
            im, what = _draw_map(ax, grid, r, vmin, vmax, y_top)
            ax.set_title(f"{m}\n{len(r['cells']):,} cells")
            ax.set_ylabel(f"{env}\n{grid.names[y]}" if not col else "")
        if im is not None:
            fig.colorbar(im, ax=axes[row].tolist(), label=what + "\n(empty: white)")
    if title:
        fig.suptitle(title)
    return fig


def archives_text(shown: dict, grids: dict) -> str:
    """What :func:`archives_figure`'s maps show, in a sentence per task: each method's cells and how far
    its elites reach along the two mapped dimensions (the largest value of each, in its units), the
    method that reaches furthest named.

    Args:
        shown: ``{(env, method): run}`` with ``cells`` and ``values`` ``(n, D)``.
        grids: ``{env: GridDescriptor}``.
    """
    out = []
    for env in dict.fromkeys(e for e, _ in shown):
        grid = grids[env]
        x, y = _map_axes(grid, None, None)
        runs = {m: r for (e, m), r in shown.items() if e == env}
        reach = {m: (np.max(np.asarray(r["values"])[:, x]), np.max(np.asarray(r["values"])[:, y]))
                 for m, r in runs.items() if len(r["cells"])}
        if not reach:
            continue
        far_x = max(reach, key=lambda m: reach[m][0])
        far_y = max(reach, key=lambda m: reach[m][1])
        parts = ", ".join(f"{display_name(m)} {len(r['cells']):,} cells ({grid.names[x]} up to {reach[m][0]:.3g}, "
                          f"{grid.names[y]} up to {reach[m][1]:.3g})" for m, r in runs.items() if m in reach)
        furthest = ("" if len(reach) == 1 else
                    f": {display_name(far_x)} reaches furthest in both {grid.names[x]} and {grid.names[y]}"
                    if far_x == far_y else f": {display_name(far_x)} reaches furthest in {grid.names[x]} and "
                                           f"{display_name(far_y)} in {grid.names[y]}")
        out.append(f"On {env}, seed 0's archive{'s hold' if len(reach) > 1 else ' holds'} {parts}{furthest}.")
    return " ".join(out)


def archive_frame(loop: int, *, snapshots, grid):
    """One frame of the archive-growth slider: the archive after ``loop`` on the final archive's colour
    scale and rows, in the descriptors' units.

    Args:
        snapshots: ``[(evaluations, cells (n,), fitness (n,)), ...]`` after the initial policies and each loop.
        grid: the task's :class:`~thesislib.envs.descriptors.GridDescriptor` (2-D).
    """
    _, cells_end, fit_end = snapshots[-1]
    _, y = _map_axes(grid, None, None)
    evals, cells, fit = snapshots[loop]
    fig, axes = figure(1, 1, height=2.8)
    im, what = _draw_map(axes[0, 0], grid, {"cells": cells, "fitness": fit}, float(fit_end.min()),
                         float(fit_end.max()), _top(grid, cells_end, y))
    axes[0, 0].set_title(f"PoMS on the Kicker, loop {loop}: {len(cells)} cells after {evals:,} evaluations")
    fig.colorbar(im, ax=axes[0, 0], label=what + "\n(empty: white)")
    return fig


def elite_frame(env: str, method: str, pick: int, *, runs: dict, grids: dict, replays: dict):
    """One frame of the gallery of found behaviours: elite ``pick`` (1: the fittest) of ``method``'s
    showcase on ``env`` as a film strip of its episode, and where it lies in the final archive.

    Args:
        runs: ``{(env, method): run}`` with the run's ``showcase`` (:func:`thesislib.qd.core.showcase.showcase`).
        grids: ``{env: GridDescriptor}``.
        replays: ``{(env, method, pick): (frames, evaluation)}`` from
            :func:`thesislib.evaluation.pictures.episode_frames` of the showcase's parameters.
    """
    run, grid = runs[(env, method)], grids[env]
    frames, ev = replays[(env, method, pick)]
    shown = run["showcase"]
    fig, axes = figure(1, 2, width=10, height=3.4, gridspec_kw={"width_ratios": [3, 2]})
    ax_strip, ax_map = axes[0]
    height, width = frames[0].shape[:2]
    draw_strip(ax_strip, frames, f"{env}, {method}: elite {pick} of {len(shown['cells'])} shown\nfitness "
                                 f"{float(shown['fitness'][pick - 1]):.3g}, {ev.length} steps",
               vertical=width > 2 * height)
    img = archive_map(grid, run["cells"], run["fitness"])[0]
    x, y = _map_axes(grid, None, None)
    _draw_map(ax_map, grid, run, float(np.nanmin(img)), float(np.nanmax(img)), _top(grid, run["cells"], y))
    coords = np.unravel_index(np.asarray(shown["cells"], dtype=np.int64), grid.shape)
    centres = [grid.lows[d] + (coords[d] + 0.5) * (grid.highs[d] - grid.lows[d]) / grid.bins[d] for d in (x, y)]
    ax_map.plot(*centres, "o", mfc="none", mec="black", ms=5, lw=0)
    ax_map.plot(centres[0][pick - 1], centres[1][pick - 1], "o", color="red", ms=7)
    ax_map.set_title("red: this elite", fontsize="medium")
    return fig


def quality_figure(runs: Chapter5Runs, qd_curves: dict, envs, methods):
    """Fig. 5.8: average fitness of the elites (top) and QD score (bottom) against evaluations in the core
    comparison, median and quartiles over the seeds.

    Args:
        qd_curves: ``{(env, method): qd_score_curve(...)}``.
    """
    fig, axes = figure(2, len(envs), width=11, height=5.2, sharex="col")
    for col, env in enumerate(envs):
        for m in methods:
            plot_band(axes[0, col], runs.core(env, m), m, key="fitness_mean", factor=1.0)
            grid, med_qd, lo, hi = qd_curves[(env, m)]
            axes[1, col].plot(grid, med_qd, color=color(m), ls=linestyle(m), label=m)
            axes[1, col].fill_between(grid, lo, hi, color=color(m), alpha=0.15, lw=0)
        axes[0, col].set_title(f"{env}: average fitness")
        axes[1, col].set_title(f"{env}: QD score")
        axes[0, col].set_ylabel("fitness (energy penalty)")
        axes[1, col].set_ylabel("sum of shifted fitness")
        axes[1, col].set_xlabel("evaluations")
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="outside lower center", ncols=4)
    return fig


def precomputed_figure(pre_split: dict):
    """Coverage against evaluations of precomputed runs, one row per file (``{name: split_precomputed(...)}``)
    and one panel per task."""
    n_cols = max(len(envs_p) for envs_p, _, _ in pre_split.values())
    fig, axes = figure(len(pre_split), n_cols, height=3.2 * len(pre_split))
    for row, (name, (envs_p, methods_p, runs_p)) in enumerate(pre_split.items()):
        for col, env in enumerate(envs_p):
            for m in methods_p:
                if runs_p[(env, m)]:
                    plot_band(axes[row, col], runs_p[(env, m)], m)
            axes[row, col].set_title(f"{env}, precomputed ({name})")
            axes[row, col].set_xlabel("evaluations")
            axes[row, col].set_ylabel("coverage (%)")
        axes[row, 0].legend()
    return fig


# ---- claims ----

#: §5.4.4's Mann-Whitney-Wilcoxon test: the highest p of the latent-space methods (PoMS, MAPE-IsoLineDD, DDE)
#: against MAPE-Iso, per task, at convergence with 5 seeds (PoMS alone on the Walker: 0.047)
THESIS_LATENT_VS_ISO_P = {"walker": 0.25, "kicker": 0.009, "striker2d": 0.21, "panda": 0.009}
#: the thesis' latent-space methods of that test (MAPE-IsoLineDD counts as one: it searches the elites' hypervolume)
LATENT_METHODS = ("poms", "mape-isolinedd", "dde")
#: the Strikers, where the thesis finds PoMS on par (A4) and all methods converging together (§5.4.4)
STRIKERS = ("striker2d", "panda")
#: the margin of the book's similarity claims: within 10 % of the other median
SIMILAR = 0.1
#: evaluations per run of the thesis' chapter 5 (2000 + 50 loops x 100 x 200, about 1e6)
THESIS_EVALUATIONS = 2000 + 50 * 100 * 200


def fitness_trend(rs) -> list[float]:
    """Per run: the change of the elites' average fitness from the initial archive (iteration 0) to
    the end, relative to the initial value's magnitude (Fig. 5.8's "trend")."""
    return [(r["log"][-1]["fitness_mean"] - r["log"][0]["fitness_mean"]) / max(abs(r["log"][0]["fitness_mean"]), 1e-12)
            for r in rs]


def _thesis_test(p: float, which: str) -> str:
    """The p of the thesis' own test on a row's runs, beside the book's (issue 40): what decides it."""
    shown = "needs 2 runs a side" if not np.isfinite(p) else f"p = {p:.2g}"
    return (f"the thesis' own test (two-sided Mann-Whitney-Wilcoxon, normal approximation) on these runs: {shown} "
            f"({which}); the verdict follows the book's exact one-sided test")


def _row_budget(evaluations, env):
    """A row's ``budget=`` for :meth:`ClaimsTable.add`: the runs' evaluations against the thesis' (None if unknown)."""
    evals = evaluations.get(env) if isinstance(evaluations, dict) else evaluations
    return (evals, THESIS_EVALUATIONS, "evaluations per run") if evals else None


#: the thesis' state-of-the-art methods (§5.4.3): A4's rivals (PoMS-pinv is the book's own variant)
SOTA_METHODS = ("mape-iso", "mape-isolinedd", "dde")
#: the thesis' relative increase of PoMS's median coverage over the next best state-of-the-art method (A4)
THESIS_A4_INCREASE = {"walker": 0.15, "kicker": 0.09}
#: Fig. 5.8's trend of the elites' average fitness by task, in the thesis' words (§5.4.5)
FIG_5_8 = {"kicker": ("up", "a slight upwards trend of the fitness"),
           "striker2d": ("up", "a slight upwards trend of the fitness"),
           "walker": ("down", "clear fitness deterioration"),
           "panda": ("constant", "mostly constant average fitness values")}


def relative_increase(poms, rivals: dict, paired: bool, draws: int = 2000) -> tuple[float, float, float, str]:
    """A4's quantity: PoMS's median coverage over the next best rival's median, minus 1, with a 95 %
    percentile bootstrap interval over the seeds (resampled jointly when ``paired``; a fixed seed, so
    the interval is the same on every machine); returns ``(increase, low, high, next_best)``."""
    rng = np.random.default_rng(20240540)
    a = np.asarray(poms, float)
    rs = {k: np.asarray(v, float) for k, v in rivals.items()}
    nxt = max(rs, key=lambda k: np.median(rs[k]))
    point = float(np.median(a) / max(np.median(rs[nxt]), 1e-12) - 1)
    boot = np.empty(draws)
    for i in range(draws):
        if paired:
            idx = rng.integers(0, a.size, a.size)
            top = max(np.median(v[idx]) for v in rs.values())
            boot[i] = np.median(a[idx]) / max(top, 1e-12) - 1
        else:
            top = max(np.median(v[rng.integers(0, v.size, v.size)]) for v in rs.values())
            boot[i] = np.median(a[rng.integers(0, a.size, a.size)]) / max(top, 1e-12) - 1
    low, high = np.percentile(boot, [2.5, 97.5])
    return point, float(low), float(high), nxt


def coverage_rows(table, final_of, envs, methods, label="", measured="", evaluations=None, paired=False,
                  precomputed=False, source="core"):
    """The core comparison's coverage claims on ``envs`` into ``table``, from the per-seed final
    coverages ``final_of[(env, m)]`` of ``methods``; ``label`` marks the rows of another scale,
    ``measured`` says where the runs come from, ``evaluations`` is the runs' budget (for the
    convergence claims and every row's budget: a number, or ``{env: number}``); ``precomputed`` marks the rows
    as computed from a committed results file; ``source`` is the variant of the rows' designs
    (:mod:`thesislib.claims.designs.ch5`: ``core``, or a committed file's name). ``paired``: the i-th run
    of every method started from the same initial population (the same seed), so method-against-method
    comparisons are paired by seed (Wilcoxon signed ranks); the thesis' own §5.4.4 test stays unpaired
    (Mann-Whitney-Wilcoxon), as the thesis ran it.

    Rows as the thesis frames them (issue 40):

    * A1, every task but the 2D-Striker: PoMS covers more than MAPE-Iso.
    * §5.4.4, the Kicker and the Panda: each latent-space method of the comparison covers more than
      MAPE-Iso (the thesis reports the highest p of the pairs); the Walker: PoMS alone (p = 0.047).
      A claim at convergence.
    * §5.3.3.1: the two Jacobian scalings perform alike (equivalence within 10 %).
    * A4, the bipedal tasks: PoMS above each state-of-the-art method (so above the next best), with
      the relative increase over the next best and its interval beside the thesis' 15 % / 9 %; the
      Strikers: on par with each (at convergence).
    * §5.4.4, the 2D-Striker: every method converges to MAPE-Iso's coverage (at convergence).
    """
    if source == "core" and not paired:
        source = "core-unpaired"
    variant = source
    for e in envs:
        values = {m: final_of[(e, m)] for m in methods}
        row = {"budget": _row_budget(evaluations, e), "precomputed": precomputed, "variant": variant}
        if e != "striker2d" and "mape-iso" in methods:
            table.add(f"A1{label}: PoMS reaches a higher coverage than MAPE-Iso on {e}", "Fig. 5.3, §5.4.4 A1",
                      claims.compare(values["poms"], values["mape-iso"], ">", paired=paired, names=("PoMS", "MAPE-Iso"),
                                     **PCT),
                      measured=f"final coverage{measured}", design="ch5.A1", **row)
        latent = [m for m in LATENT_METHODS if m in methods]
        if "mape-iso" in methods and latent and e in ("kicker", "panda"):
            missing = [m for m in LATENT_METHODS if m not in methods]
            thesis_p = max(mann_whitney(values[m], values["mape-iso"]) for m in latent)
            table.add(f"§5.4.4{label}: each latent-space method covers more than MAPE-Iso on {e}",
                      f"one-sided Mann-Whitney-Wilcoxon at convergence, highest p of PoMS, MAPE-IsoLineDD and DDE "
                      f"against MAPE-Iso: p = {THESIS_LATENT_VS_ISO_P[e]:g}",
                      claims.all_of({m: claims.compare(values[m], values["mape-iso"], ">", names=(m, "MAPE-Iso"), **PCT)
                                     for m in latent}, what=f"{', '.join(latent)} against MAPE-Iso"),
                      measured=f"final coverage{measured}"
                      + (f"; {', '.join(missing)} not in this comparison" if missing else "")
                      + f"; {_thesis_test(thesis_p, 'highest of the pairs')}", design="ch5.5.4.4", **row)
        elif "mape-iso" in methods and "poms" in methods and e == "walker":
            table.add(f"§5.4.4{label}: PoMS covers more than MAPE-Iso on {e}",
                      "one-sided Mann-Whitney-Wilcoxon at convergence: PoMS p = 0.047 (the other latent methods: "
                      "inconclusive, highest p 0.25)",
                      claims.compare(values["poms"], values["mape-iso"], ">", names=("PoMS", "MAPE-Iso"), **PCT),
                      measured=(
                          f"final coverage{measured}; "
                          f"{_thesis_test(mann_whitney(values['poms'], values['mape-iso']), 'PoMS against MAPE-Iso')}"),
                      design="ch5.5.4.4-walker", **row)
        if "poms-pinv" in methods:
            table.add(f"§5.3.3.1{label}: both Jacobian scalings achieve similar performance on {e}",
                      "§5.3.3.1 (eq. 5.7 and its pseudo-inverse)",
                      claims.similar(values["poms"], values["poms-pinv"], tolerance=SIMILAR,
                                     names=("eq. 5.7", "pseudo-inverse"), **PCT),
                      measured=f"final coverage; the pseudo-inverse form at eq. 5.7's median decoded step{measured}",
                      design="ch5.5.3.3.1", **row)
        sota = [m for m in SOTA_METHODS if m in methods]
        absent = [m for m in SOTA_METHODS if m not in methods]
        if e not in STRIKERS and sota:
            inc, low, high, nxt = relative_increase(values["poms"], {m: values[m] for m in sota}, paired)
            thesis = THESIS_A4_INCREASE.get(e)
            where = ("" if thesis is None else
                     f"; the thesis' {100 * thesis:.0f} % is "
                     f"{'inside' if low <= thesis <= high else 'outside'} the interval")
            table.add(f"A4{label}: PoMS covers more than the next best state-of-the-art method on {e}",
                      "§5.4.4 A4: +15 % (Walker) and +9 % (Kicker) median coverage over the next best",
                      claims.all_of({m: claims.compare(values["poms"], values[m], ">", names=("PoMS", m), paired=paired,
                                                       **PCT) for m in sota},
                                    what="PoMS against each state-of-the-art method"),
                      measured=f"final coverage; relative increase over the next best ({nxt}) {100 * inc:+.0f} % "
                               f"(95 % bootstrap interval {100 * low:+.0f} % to {100 * high:+.0f} %){where}"
                               + (f"; {', '.join(absent)} not in this comparison" if absent else "") + measured,
                      design="ch5.A4", **row)
        elif sota:
            table.add(f"A4{label}: PoMS is on par with the state-of-the-art methods on {e}",
                      "§5.4.4 A4: on par in both Striker environments at convergence",
                      claims.all_of({m: claims.similar(values["poms"], values[m], tolerance=SIMILAR,
                                                       names=("PoMS", m), **PCT) for m in sota},
                                    what=f"PoMS within ±{SIMILAR:.0%} of each state-of-the-art method"),
                      measured="final coverage" + (f"; {', '.join(absent)} not in this comparison" if absent else "")
                               + measured, design="ch5.A4-strikers", **row)
        if e == "striker2d" and "mape-iso" in methods:
            others = [m for m in methods if m != "mape-iso"]
            spread = ", ".join(f"{m} {median(values[m]):.2f} %" for m in methods)
            highest_p = max(mann_whitney(values[m], values["mape-iso"]) for m in others)
            table.add(f"§5.4.4{label}: all methods converge to the same coverage on {e}",
                      f"§5.4.4: p = {THESIS_LATENT_VS_ISO_P[e]:g}, \"all approaches converging to the same value\"",
                      claims.all_of({m: claims.similar(values[m], values["mape-iso"], tolerance=SIMILAR,
                                                       names=(m, "MAPE-Iso"), **PCT) for m in others},
                                    what=f"each method within ±{SIMILAR:.0%} of MAPE-Iso"),
                      measured=f"final coverage, medians: {spread}{measured}; "
                               f"{_thesis_test(highest_p, 'highest p against MAPE-Iso')}",
                      design="ch5.5.4.4-converge", **row)


def quality_rows(table, trend_of, envs, methods, label="", measured="", evaluations=None, precomputed=False,
                 source="core", paired=True):
    """The Fig. 5.8 claims on ``envs`` into ``table`` (:data:`FIG_5_8`, in the thesis' words): on the
    Kicker and the 2D-Striker a slight upward trend of the elites' average fitness, on the Walker a
    deterioration, on the Panda a constant value. ``trend_of[(env, m)]``: per-run relative changes from
    :func:`fitness_trend` (each run against its own initial archive); each of the thesis' methods in
    ``methods`` is tested against no change (signed ranks over its runs), joined over the methods
    (Holm). ``source``, ``evaluations`` and ``precomputed``: as for :func:`coverage_rows`; ``paired``
    False names the unpaired variant of the core's design (runs read from elsewhere)."""
    variant = "core-unpaired" if source == "core" and not paired else source
    thesis_methods = [m for m in methods if m != "poms-pinv"]
    for e in envs:
        if e not in FIG_5_8:
            continue
        kind, words = FIG_5_8[e]
        per_method = ", ".join(f"{m} {100 * median(trend_of[(e, m)]):+.0f} %" for m in thesis_methods)
        change = {m: [100 * v for v in trend_of[(e, m)]] for m in thesis_methods}
        names = lambda m: (f"{m}: change of the average fitness", "no change")  # noqa: E731
        if kind == "constant":
            evidence = claims.all_of({m: claims.similar(change[m], 0.0, tolerance=10.0, relative=False, unit=" %",
                                                        fmt=".0f", per="runs", names=names(m))
                                      for m in thesis_methods}, what="each method within ±10 % of no change")
            claim = f"The elites' average fitness stays about constant on {e}{label}"
        else:
            expect = ">" if kind == "up" else "<"
            evidence = claims.all_of({m: claims.compare(change[m], 0.0, expect, unit=" %", fmt=".0f", per="runs",
                                                        names=names(m)) for m in thesis_methods},
                                     what=f"each method's change {'above' if kind == 'up' else 'below'} zero")
            claim = (f"The elites' average fitness shows a slight upward trend on {e}{label}" if kind == "up" else
                     f"The elites' average fitness deteriorates on {e}{label}")
        table.add(claim, f"Fig. 5.8, §5.4.5 (\"{words}\")", evidence,
                  measured=f"from the initial archive to the end of each run, per method; medians: "
                           f"{per_method}{measured}", budget=_row_budget(evaluations, e), precomputed=precomputed,
                  design=f"ch5.fig5.8-{kind}", variant=variant)


def core_rows(table, final_of, trend_of, envs, methods, label="", measured="", evaluations=None, paired=False,
              precomputed=False, source="core"):
    """The core comparison's claims rows (A1, §5.4.4, §5.3.3.1, A4, Fig. 5.8) on ``envs``:
    :func:`coverage_rows` and :func:`quality_rows`."""
    coverage_rows(table, final_of, envs, methods, label=label, measured=measured, evaluations=evaluations,
                  paired=paired, precomputed=precomputed, source=source)
    quality_rows(table, trend_of, envs, methods, label=label, measured=measured, evaluations=evaluations,
                 precomputed=precomputed, source=source, paired=paired)
