"""The thesis' comparison on the Kicker at its budget (issue 41; chapter 5's section "At the thesis'
budget"): which runs pair by seed, each method's coverage at the budgets the book and the thesis
report, and the figure that puts the thesis-budget runs beside the book's smaller ones.

Runs here are run summaries (:mod:`thesislib.qd.io.runs`) as a committed file holds them
(:func:`thesislib.qd.io.precomputed.read`): ``log`` is one entry per loop, ``log[0]`` the initial
archive. The thesis' Kicker runs are 2000 initial policies and 50 loops of 100 iterations x 200
children (§5.4.2), so a run logs 2,000, 22,000, ..., 1,002,000 evaluations.
"""

from __future__ import annotations

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.ticker import EngFormatter

from ...plotting import color, figure
from ..methods.registry import display_name
from .chapter5_report import plot_band, qd_score_curve
from .stats import curve, quartiles

__all__ = ["THESIS_FILE", "MARKS", "paired_by_seed", "coverage_at", "at_common_budget", "marks_rows", "budget_status",
           "reading_text", "thesis_budget_figure"]

#: the stem of the study's committed file in ``book/precomputed/``
THESIS_FILE = "thesis-kicker"
#: the budgets at which the chapter (and the issue's closing note) reports the median coverage: about 10 %,
#: 30 % and all of the thesis' 1,002,000 evaluations; each run is read at its first logged count at or past one
MARKS = (100_000, 300_000, 1_000_000)
#: line style of each source in the figure: the thesis-budget runs bold, the book's smaller runs thin
_SOURCE_STYLE = {0: {"lw": 2.0, "ls": "-"}, 1: {"lw": 1.0, "ls": ":"}, 2: {"lw": 1.0, "ls": "--"}}


def paired_by_seed(runs) -> bool:
    """Whether every seed's runs started from one initial population, so that method-against-method
    comparisons pair by seed: for each ``(env, seed)``, every run's initial archive has the same size
    (the same cells: one population, one grid), and runs whose initial elites were kept by the same
    rule (``initial_add``: the authors' bookkeeping keeps each cell's first policy, the others the
    archive's add condition) have the same fitness sum. Files written before issue 41 carry no
    ``initial_add``; their runs are compared as one group."""
    sizes, sums = {}, {}
    for r in runs:
        first = r["log"][0]
        key = (r["env"], r["seed"])
        sizes.setdefault(key, set()).add(first["size"])
        sums.setdefault(key + (r.get("initial_add", ""),), set()).add(first["fitness_sum"])
    return all(len(v) == 1 for v in sizes.values()) and all(len(v) == 1 for v in sums.values())


def coverage_at(runs, evaluations: int) -> tuple[list[float], int | None]:
    """Each run's coverage (%) at its first logged count at or past ``evaluations``, and that count
    (the largest over the runs; ``([], None)`` if a run has not reached ``evaluations``)."""
    values, reached = [], []
    for r in runs:
        entry = next((e for e in r["log"] if e["evaluations"] >= evaluations), None)
        if entry is None:
            return [], None
        values.append(100 * entry["coverage"])
        reached.append(entry["evaluations"])
    return values, (max(reached) if reached else None)


def at_common_budget(by_method: dict) -> tuple[dict, int]:
    """``({method: runs}, evaluations)``: every run's log cut at the fewest evaluations any run reached,
    so that rows judged on final values compare the runs at one budget (a file written with
    ``summarise --loops N`` may hold runs that went further). The final archives are left as they are."""
    least = min((r["log"][-1]["evaluations"] for rs in by_method.values() for r in rs), default=0)
    return ({m: [dict(r, log=[e for e in r["log"] if e["evaluations"] <= least]) for r in rs]
             for m, rs in by_method.items()}, least)


def marks_rows(sources: dict, marks=MARKS) -> list[tuple]:
    """Rows ``(source, method, seeds, cell per mark ...)`` of a table: each source's (``{name: {method:
    runs}}``) median coverage and quartiles at each of ``marks``, with the count it was read at; "—"
    where the runs stop before a mark. A method whose runs stop before the first mark has no row (the
    figure draws it)."""
    rows = []
    for name, by_method in sources.items():
        for m, rs in by_method.items():
            if not rs:
                continue
            cells = []
            for mark in marks:
                vals, at = coverage_at(rs, mark)
                cells.append("—" if at is None else
                             f"{np.median(vals):.1f} % ({np.percentile(vals, 25):.1f}–{np.percentile(vals, 75):.1f}) "
                             f"at {at:,}")
            if any(c != "—" for c in cells):
                rows.append((name, display_name(m), len(rs), *cells))
    return rows


def budget_status(by_method: dict, methods, seeds: int, target: int) -> dict:
    """What the file holds against the study's plan: ``{"evaluations": the fewest any run reached,
    "complete": every method has ``seeds`` runs at ``target``, "missing": [methods with fewer runs or
    none], "held": {method: runs held}, "share": evaluations / target, "text": that in a phrase}``."""
    reached = [r["log"][-1]["evaluations"] for rs in by_method.values() for r in rs]
    held = {m: len(by_method.get(m, [])) for m in methods}
    missing = [m for m in methods if held[m] < seeds]
    least = min(reached) if reached else 0
    complete = not missing and least >= target
    lacking = ", ".join(f"{display_name(m)} ({held[m]} of {seeds} seeds)" if held[m] else f"{display_name(m)} (none)"
                        for m in missing)
    text = ("complete: every run at the thesis' budget" if complete else
            f"interim: every run at {least:,} of {target:,} evaluations ({least / target:.0%})"
            + (f"; not yet in the file: {lacking}" if missing else ""))
    return {"evaluations": least, "complete": complete, "missing": missing, "held": held, "share": least / target,
            "text": text}


def reading_text(by_method: dict, marks=MARKS) -> str:
    """One sentence per mark the runs reach: the methods by median coverage there, highest first."""
    parts = []
    for mark in marks:
        med = {}
        at = None
        for m, rs in by_method.items():
            vals, reached = coverage_at(rs, mark) if rs else ([], None)
            if reached is not None:
                med[m], at = float(np.median(vals)), max(at or 0, reached)
        if med:
            ranked = sorted(med.items(), key=lambda kv: -kv[1])
            parts.append(f"at {at:,} evaluations " + ", ".join(f"{display_name(m)} {v:.1f} %" for m, v in ranked))
    return "; ".join(parts)


def thesis_budget_figure(sources: dict, target: int):
    """Coverage against evaluations of the thesis-budget runs and, for scale, the book's smaller runs on
    the same axes (``sources``: ``{name: {method: runs}}``, the thesis-budget file first, drawn bold;
    the others thin), on a linear axis to ``target`` and on a log axis; below, the thesis-budget runs'
    average fitness and QD score over the run (Fig. 5.8; the QD score shifts every fitness by the
    lowest any of those runs logged). Median and 25-75 % band over the seeds."""
    fig, axes = figure(2, 2, width=11, height=9.0)
    names = list(sources)
    for i, name in enumerate(names):
        style = _SOURCE_STYLE[min(i, 2)]
        for m, rs in sources[name].items():
            if not rs:
                continue
            grid, vals = curve([r["log"] for r in rs])
            med, lo, hi = quartiles(100 * vals)
            for ax in axes[0]:
                ax.plot(grid, med, color=color(m), lw=style["lw"], ls=style["ls"])
                if i == 0 and len(rs) > 1:
                    ax.fill_between(grid, lo, hi, color=color(m), alpha=0.15, lw=0)
    axes[0, 0].set_xlim(0, 1.04 * target)
    axes[0, 1].set_xscale("log")
    axes[0, 0].set_title("coverage, to the thesis' budget")
    axes[0, 1].set_title("coverage, log axis")
    for ax in axes[0]:
        ax.axvline(target, color="0.6", lw=0.8)
        ax.set_ylabel("coverage (%)")
    main = sources[names[0]]
    logged = [e["fitness_min"] for rs in main.values() for r in rs for e in r["log"]]
    offset = min(logged) if logged else 0.0
    for m, rs in main.items():
        if not rs:
            continue
        plot_band(axes[1, 0], rs, m, key="fitness_mean", factor=1.0)
        grid, med, lo, hi = qd_score_curve(rs, offset)
        axes[1, 1].plot(grid, med, color=color(m), lw=1.5)
        if len(rs) > 1:
            axes[1, 1].fill_between(grid, lo, hi, color=color(m), alpha=0.15, lw=0)
    axes[1, 0].set_title(f"average fitness ({names[0]})")
    axes[1, 1].set_title(f"QD score ({names[0]})")
    axes[1, 0].set_ylabel("fitness (energy penalty)")
    axes[1, 1].set_ylabel("sum of shifted fitness")
    axes[1, 1].yaxis.set_major_formatter(EngFormatter(sep=""))
    for ax in axes.flat:
        ax.set_xlabel("evaluations")
        ax.xaxis.set_major_formatter(EngFormatter(sep=""))
    shown = list(dict.fromkeys(m for by_method in sources.values() for m, rs in by_method.items() if rs))
    handles = [Line2D([], [], color=color(m), lw=2) for m in shown]
    labels = [display_name(m) for m in shown]
    for i, name in enumerate(names):
        style = _SOURCE_STYLE[min(i, 2)]
        seeds = sorted({len(rs) for rs in sources[name].values() if rs})
        handles.append(Line2D([], [], color="0.3", lw=style["lw"], ls=style["ls"]))
        labels.append(f"{name} ({'/'.join(map(str, seeds))} seeds)")
    fig.legend(handles, labels, loc="outside lower center", ncols=4, fontsize="small")
    return fig
