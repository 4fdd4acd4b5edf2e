"""Figures of chapter 4 (parameter manifolds) from the collections and models the notebook made.

The chapter runs one MAP-Elites collection per add condition and seed
(:func:`thesislib.qd.studies.chapter4.run_collections`), measures them
(:mod:`thesislib.qd.core.metrics`) and trains autoencoders on three of them
(:mod:`thesislib.manifold`); this module draws what came out, one function per figure,
each returning the matplotlib figure for the notebook to show:

* :func:`sizes_figure`               Fig. 4.2: collection size against evaluations per add condition
* :func:`neighbour_distance_figure`  Fig. 4.3: each elite's mean distance to its neighbours, per condition
* :func:`correlation_figure`         Fig. 4.4: parameter correlation matrices and their spread σ
* :func:`pca_tsne_figure`            variance explained by principal components, and a t-SNE embedding
* :func:`tmaps_figure`               Figs. 4.5-4.6: log10 T(z) (eq. 4.2) over the latent plane
* :func:`training_figure`            Fig. 4.7: training and held-out reconstruction loss
* :func:`precomputed_figure`         the committed studies, a row each: size against evaluations, final sizes
* :func:`precomputed_training_figure`  Fig. 4.7 on the committed studies: every seed's AE-FC loss curves

Nothing in the library imports this module; the chapter notebook does.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import StrMethodFormatter

from ...plotting import color, failed_cmap, figure
from .chapter4_claims import evaluations_to

__all__ = ["sizes_figure", "neighbour_distance_figure", "correlation_figure", "pca_tsne_figure", "tmaps_figure",
           "training_figure", "precomputed_figure", "precomputed_training_figure"]


def sizes_figure(runs: dict, conditions, seeds):
    """Fig. 4.2: filled cells against evaluations, median over the seeds of each add condition.

    Args:
        runs: ``{(condition, seed): (archive, log)}`` from :func:`~thesislib.qd.studies.chapter4.run_collections`;
            every run of a condition logs at the same evaluation counts.
    """
    fig, axes = figure(1, 1, width=7, height=3.4)
    for c in conditions:
        curves = np.array([[e.size for e in runs[(c, s)][1]] for s in seeds])
        evals = [e.evaluations for e in runs[(c, seeds[0])][1]]
        axes[0, 0].plot(evals, np.median(curves, axis=0), label=c, color=color(c))
    axes[0, 0].set_xlabel("evaluations")
    axes[0, 0].set_ylabel("filled cells")
    axes[0, 0].legend(ncols=2)
    axes[0, 0].set_title(f"median over {len(seeds)} seed" + ("s" if len(seeds) > 1 else ""))
    return fig


def neighbour_distance_figure(maps: dict, archives: dict, grid):
    """Fig. 4.3: each elite's mean L2 distance to the elites of its neighbouring cells, one panel per
    collection on one colour scale, zoomed onto the part of the grid any collection reached.

    Args:
        maps: ``{condition: (n_cells,) distances}`` (:func:`thesislib.qd.neighbour_distance_map`; NaN: empty).
        archives: ``{condition: GridArchive}``, the collections the maps are of (at most seven).
        grid: their :class:`~thesislib.envs.descriptors.GridDescriptor` (2-D: max ball height x final ball x).
    """
    conditions = list(maps)
    filled = np.concatenate([np.array(np.unravel_index(archives[c].cells, grid.shape)).T for c in conditions])
    (r0, c0), (r1, c1) = filled.min(axis=0), filled.max(axis=0) + 1
    row_edges = np.linspace(grid.lows[0], grid.highs[0], grid.shape[0] + 1)
    col_edges = np.linspace(grid.lows[1], grid.highs[1], grid.shape[1] + 1)
    fig, axes = figure(2, 4, width=12, height=5.4, sharex=True, sharey=True)
    lo = min(np.nanmin(d) for d in maps.values())
    hi = max(np.nanmax(d) for d in maps.values())
    for ax, c in zip(axes.flat, conditions):
        img = maps[c].reshape(grid.shape)[r0:r1, c0:c1]
        im = ax.imshow(img, origin="lower", aspect="auto", cmap=failed_cmap("viridis", "white"),
                       interpolation="nearest", extent=(col_edges[c0], col_edges[c1], row_edges[r0], row_edges[r1]),
                       vmin=lo, vmax=hi)
        ax.set_title(f"{c}\n{archives[c].size} elites")  # two lines: four long names side by side would overlap
        ax.grid(False)
    axes[1, 3].axis("off")
    for ax in axes[1, :3]:
        ax.set_xlabel("final ball x")
    for ax in axes[:, 0]:
        ax.set_ylabel("max ball height")
    fig.colorbar(im, ax=axes[1, 3], label="mean L2 distance to neighbours")
    return fig


def correlation_figure(shown: dict, spreads: dict, n: int = 150):
    """Fig. 4.4: correlation coefficients between the first ``n`` policy parameters of each collection.

    Args:
        shown: ``{condition: (n, n)}`` the top-left block of each collection's correlation matrix
            (:func:`thesislib.qd.parameter_correlation`; the full matrix is P x P).
        spreads: ``{condition: σ}``, the spread of all its coefficients (:func:`thesislib.qd.correlation_spread`).
    """
    fig, axes = figure(2, 4, width=12, height=5.6)
    for ax, (c, block) in zip(axes.flat, shown.items()):
        im = ax.imshow(block, cmap=plt.get_cmap("RdBu_r", 11), vmin=-1, vmax=1, interpolation="nearest")
        ax.set_title(f"{c}\nσ = {spreads[c]:.2f}")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.grid(False)
    for ax in axes[:, 0]:
        ax.set_ylabel(f"parameter i (first {n})")
    for ax in axes[1, :3]:
        ax.set_xlabel(f"parameter j (first {n})")
    axes[1, 3].axis("off")
    fig.colorbar(im, ax=axes[1, 3], label="correlation (11 levels)")
    return fig


def pca_tsne_figure(explained, embedding, values, latent: int, label: str = "random"):
    """The cumulative variance explained by a collection's principal components (left, with the
    autoencoders' latent size marked) and a t-SNE embedding of its policies (right).

    Args:
        explained: ``(K,)`` cumulative share of the variance of the first 1..K components.
        embedding: ``(N, 2)`` the t-SNE coordinates of the N policies.
        values: ``(N,)`` what colours them (the ball's final x).
        label: the collection's add condition (its colour).
    """
    fig, axes = figure(1, 2, width=10, height=3.4)
    axes[0, 0].plot(np.arange(1, explained.size + 1), explained, color=color(label))
    axes[0, 0].axvline(latent, color="0.5", ls="--", lw=1, label=f"latent size {latent}")
    axes[0, 0].set_xlabel("principal components")
    axes[0, 0].set_ylabel("explained variance")
    axes[0, 0].legend()
    sc = axes[0, 1].scatter(embedding[:, 0], embedding[:, 1], c=values, s=8, cmap="viridis")
    axes[0, 1].set_title("t-SNE of the collection, coloured by final ball x")
    axes[0, 1].set_xticks([])
    axes[0, 1].set_yticks([])
    fig.colorbar(sc, ax=axes[0, 1])
    return fig


def tmaps_figure(tmaps: dict, models, collections):
    """Figs. 4.5-4.6: log10 T(z) (eq. 4.2) over the plane of each collection's two main latent
    directions, one row per model and one column per collection, on one colour scale for every panel.

    Args:
        tmaps: ``{(collection, model): (T (n, n), u (n,), v (n,), Z)}`` from
            :func:`thesislib.manifold.transformation_map`.
    """
    fig, axes = figure(len(models), len(collections), width=11, height=2.9 * len(models), sharex=False)
    logs = {(c, name): np.log10(tmaps[(c, name)][0] + 1e-300) for name in models for c in collections}
    lo = min(float(np.min(v)) for v in logs.values())
    hi = max(float(np.max(v)) for v in logs.values())
    for i, name in enumerate(models):
        for j, c in enumerate(collections):
            T, u, v, Zd = tmaps[(c, name)]
            im = axes[i, j].imshow(logs[(c, name)], origin="lower", aspect="auto",
                                   extent=(u[0], u[-1], v[0], v[-1]), cmap="magma", vmin=lo, vmax=hi)
            axes[i, j].set_title(f"{name}, {c}:\nmedian T = {np.median(T):.1e}", fontsize=9)
            axes[i, j].set_xlabel("latent dir. 1" if i == len(models) - 1 else "")
            axes[i, j].set_ylabel("latent dir. 2" if j == 0 else "")
            axes[i, j].grid(False)
    fig.colorbar(im, ax=axes.ravel().tolist(), label="log10 T(z)")
    return fig


def training_figure(histories: dict, collections, best_test: dict, model: str = "ae-fc"):
    """Fig. 4.7: training (solid) and held-out (dashed) reconstruction loss per epoch, one panel per collection.

    Args:
        histories: ``{(collection, model): TrainHistory}`` with per-epoch ``train`` and ``test`` losses.
        best_test: ``{collection: the lowest held-out loss}``, for the panel titles.
    """
    fig, axes = figure(1, len(collections), width=11, height=3.0, sharey=True)
    for ax, c in zip(axes[0], collections):
        h = histories[(c, model)]
        ax.plot(h.train, label="train", color=color(c))
        ax.plot(h.test, label="held out", color=color(c), ls="--")
        ax.set_title(f"{c}\nbest held-out {best_test[c]:.0f}")
        ax.set_xlabel("epoch")
        ax.set_yscale("log")
    axes[0, 0].set_ylabel("reconstruction loss (sum of squares)")
    axes[0, 0].legend()
    return fig


def precomputed_figure(studies: dict):
    """The committed studies ``{file name: entries of :func:`thesislib.qd.studies.chapter4_files.read`}``,
    one row each: collection size against evaluations per add condition (median over seeds, drawn as far
    as every seed ran, the seeds' range shaded), and the final size of every collection beside the
    thousand-elite mark (for collections that ran until a size: the evaluations each took to reach it)."""
    fig, axes = figure(len(studies), 2, width=10, height=3.4 * len(studies) + 0.5)  # + the legend
    for (name, entries), (ax, ax2) in zip(studies.items(), axes):
        conditions = list(dict.fromkeys(e["condition"] for e in entries))
        study = name.removesuffix(".json")
        for c in conditions:
            runs = [np.array(e["log"]) for e in entries if e["condition"] == c]
            n = min(len(r) for r in runs)
            evals = runs[0][:n, 0]
            sizes = np.array([r[:n, 1] for r in runs])
            ax.plot(evals, np.median(sizes, axis=0), color=color(c), label=c)
            ax.fill_between(evals, sizes.min(axis=0), sizes.max(axis=0), color=color(c), alpha=0.15, lw=0)
        ax.set(xlabel="evaluations", ylabel="filled cells", title=f"{study}: size against evaluations")
        ax.xaxis.set_major_formatter(StrMethodFormatter("{x:,.0f}"))
        stop = entries[0].get("stop_size")
        for k, c in enumerate(conditions):
            if stop is None:
                finals = [e["size"] for e in entries if e["condition"] == c]
            else:  # collections that ran until they held `stop` elites: what each took
                finals = [np.nan if (v := evaluations_to(e["log"], stop)) is None else v
                          for e in entries if e["condition"] == c]
            ax2.scatter([k] * len(finals), finals, color=color(c), s=18)
        ax2.set_xticks(range(len(conditions)), conditions, rotation=35, ha="right")
        if stop is None:
            ax2.axhline(1000, color="0.4", ls=":", lw=1)
            ax2.set(ylabel="final size", title=f"{study}: final sizes (dotted: 1,000)")
        else:
            ax.axhline(stop, color="0.4", ls=":", lw=1)
            ax2.set(ylabel="evaluations", title=f"{study}: evaluations to {stop:,} elites")
            ax2.yaxis.set_major_formatter(StrMethodFormatter("{x:,.0f}"))
    # one legend for every row (a condition has one colour throughout), below the panels, off the curves
    labelled = {label: handle for ax in axes[:, 0] for handle, label in zip(*ax.get_legend_handles_labels())}
    fig.legend(labelled.values(), labelled.keys(), loc="outside lower center", ncol=4, fontsize="small")
    return fig


def precomputed_training_figure(studies: dict, model: str = "ae-fc"):
    """Fig. 4.7 on the committed studies ``{file name: entries}``: ``model``'s training (solid) and
    held-out (dashed) loss per epoch on every seed's collection, one row per study, one panel per add
    condition the models were trained on. Studies without models are left out; None if none has them."""
    shown = {name: entries for name, entries in studies.items() if any(model in e["models"] for e in entries)}
    if not shown:
        return None
    columns = list(dict.fromkeys(e["condition"] for entries in shown.values() for e in entries if model in e["models"]))
    fig, axes = figure(len(shown), len(columns), width=11, height=3.0 * len(shown), sharey="row")
    for (name, entries), row in zip(shown.items(), axes):
        for ax, c in zip(row, columns):
            trained = [e for e in entries if e["condition"] == c and model in e["models"]]
            for e in trained:
                m = e["models"][model]
                ax.plot(m["train"], color=color(c), lw=1)
                ax.plot(m["test"], color=color(c), lw=1, ls="--")
            best = np.median([min(e["models"][model]["test"]) for e in trained]) if trained else np.nan
            ax.set_title(f"{c}\nbest held-out {best:.0f} (median)")
            ax.set_yscale("log")
        row[0].set_ylabel(f"{name.removesuffix('.json')}\nreconstruction loss")
    for ax in axes[-1]:
        ax.set_xlabel("epoch")
    return fig

