"""Why PoMS trails at the book's budget (issue 39): what each operator finds, and the diagnosis study.

Chapter 5's notebook reads runs (the book's own, ``book/precomputed/*.json``) and shows:

* operator accounting: :func:`kind_rates` (each kind of child's share of a loop's children and its
  new-cell rate, per run and loop, from the counts every run logs since issue 39;
  :mod:`thesislib.qd.core.accounting`), :func:`operators_figure`, :func:`rates_rows` (a table), and
  :func:`thesis_reading`, the numbers behind the sentence on the thesis' reading of its mixing-ratio
  panels (Figs. 5.3-5.4: a spike towards parameter space early, then the latent space, dips that go
  with jumps in discovery);
* the diagnosis study (``python -m thesislib chapter5 --study diagnose ...``, see
  :data:`~thesislib.qd.studies.chapter5.DIAGNOSE_STUDIES`): :func:`diagnosis_groups` picks its rows,
  :func:`coverage_at` reads every run at one evaluation count, :func:`diagnosis_figure` draws the
  curves, :func:`diagnosis_rows` adds the claims rows, paired by seed.

Nothing in the library imports this module; the chapter notebook does.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.stats import spearmanr

from ... import claims
from ...plotting import color, figure, linestyle
from ..core.accounting import loop_rates
from .stats import curve, quartiles

__all__ = ["BOOK_POMS", "BOOK_ISO", "CONTROL", "kind_rates", "operators_figure", "rates_rows", "thesis_reading",
           "first_loop", "DIAGNOSIS_ROWS", "diagnosis_groups", "coverage_at", "reached", "diagnosis_figure",
           "diagnosis_rows"]

PCT = dict(unit=" %", fmt=".2f")


def _nan_quiet(f):
    """``f`` with numpy's all-NaN warnings silenced: a kind may make no child in a loop (DDE's bandit),
    which is a NaN rate there, not a problem."""
    def quiet(*args, **kwargs):
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", "All-NaN slice", RuntimeWarning)
            warnings.filterwarnings("ignore", "Mean of empty slice", RuntimeWarning)
            return f(*args, **kwargs)
    quiet.__doc__, quiet.__name__ = f.__doc__, f.__name__
    return quiet


def _pct(x: float) -> str:
    return "—" if not np.isfinite(x) else f"{x:.2f}"


# ---- operator accounting ----

def kind_rates(rs) -> dict | None:
    """The per-loop accounting of the runs ``rs`` (summaries with a ``log``), or ``None`` if any run's
    log has no counts (made before they existed).

    Returns ``{"evaluations": (L,) median evaluations at each loop's end, "kinds": {kind: {"share":
    (runs, L), "new_rate": (runs, L), "made": (runs, L), "new": (runs, L)}}}`` over the loops every run
    reached (NaN where a run made no child of that kind in a loop)."""
    per_run = [loop_rates(r["log"]) for r in rs]
    if not per_run or any(p is None for p in per_run):
        return None
    n_loops = min(len(p) for p in per_run)
    kinds = sorted({k for p in per_run for loop in p[:n_loops] for k in loop["kinds"]},
                   key=lambda k: ("latent", "parameter", "crossover", "iso-line", "iso").index(k)
                   if k in ("latent", "parameter", "crossover", "iso-line", "iso") else 9)
    out = {"evaluations": np.median([[loop["evaluations"] for loop in p[:n_loops]] for p in per_run], axis=0),
           "kinds": {}}
    for k in kinds:
        get = lambda key: np.array([[loop["kinds"].get(k, {}).get(key, np.nan) for loop in p[:n_loops]]  # noqa: E731
                                    for p in per_run], dtype=np.float64)
        out["kinds"][k] = {"share": get("share"), "new_rate": get("new_rate"), "made": get("made"), "new": get("new")}
    return out


@_nan_quiet
def operators_figure(groups: dict):
    """Each kind's share of a loop's children (top) and the share of them that filled an empty cell
    (bottom), per loop: median and quartiles over the seeds, one column per group (``{label: runs}``;
    groups without counts are left out)."""
    rated = {label: kr for label, rs in groups.items() if (kr := kind_rates(rs)) is not None}
    fig, axes = figure(2, max(len(rated), 1), width=max(4.2 * len(rated), 6), height=5.6, sharey="row")
    for col, (label, kr) in enumerate(rated.items()):
        x = kr["evaluations"]
        for k, v in kr["kinds"].items():
            for row, key, factor in ((0, "share", 1.0), (1, "new_rate", 100.0)):
                med, lo, hi = quartiles(factor * v[key])
                axes[row, col].plot(x, med, marker="o", ms=3, label=k, color=color(k), ls=linestyle(k))
                if v[key].shape[0] > 1:
                    axes[row, col].fill_between(x, lo, hi, color=color(k), alpha=0.15, lw=0)
        axes[0, col].set_title(label)
        axes[0, col].set_ylim(-0.05, 1.05)
        axes[1, col].set_xlabel("evaluations (end of loop)")
        axes[0, col].legend(fontsize="small")
    axes[0, 0].set_ylabel("share of the loop's children")
    axes[1, 0].set_ylabel("new cells per 100 children")
    return fig


@_nan_quiet
def rates_rows(groups: dict) -> list[tuple]:
    """Table rows ``(group, kind, share of all children, new cells per 100 children: first loop, last loop,
    whole run)`` (medians over the seeds; the whole run: total new cells over total children) for every
    group with counts."""
    rows = []
    for label, rs in groups.items():
        kr = kind_rates(rs)
        if kr is None:
            continue
        total = sum(np.nansum(v["made"], axis=1) for v in kr["kinds"].values())
        for k, v in kr["kinds"].items():
            made, new = np.nansum(v["made"], axis=1), np.nansum(v["new"], axis=1)
            whole = np.where(made > 0, new / np.maximum(made, 1), np.nan)
            rows.append((label, k, f"{np.median(made / total):.2f}", _pct(100 * np.nanmedian(v["new_rate"][:, 0])),
                         _pct(100 * np.nanmedian(v["new_rate"][:, -1])), _pct(100 * np.nanmedian(whole))))
    return rows


@_nan_quiet
def thesis_reading(rs) -> dict | None:
    """The numbers behind the thesis' reading of PoMS's mixing ratio (the share of parameter-space
    children, per iteration) on the runs ``rs``, or ``None`` without counts:

    * ``early``: the median over runs of the share in the first 10 % of iterations after the initial
      batch, ``later``: of the share in the rest; a *spike towards parameter space early* is
      ``early > later``, *then the latent space* is ``later < 0.5``;
    * ``rho``: the median over runs of Spearman's correlation, over the iterations, between the share
      and the new cells of the iteration, each taken from its loop's mean (both drift over a run, which
      alone would correlate them); *dips that go with jumps in discovery* is ``rho < 0`` (fewer
      parameter-space children where more cells are found), ``rho_runs`` how many runs have it below 0;
    * ``latent_rate`` / ``parameter_rate``: the median over runs of each kind's new cells per 100
      children over the whole run.

    On logs at loop resolution (``summarise --resolution loop``) a row is a loop: ``early`` is then the
    first 10 % of the loops, and ``rho``, which needs the iterations within a loop, is NaN.
    """
    if kind_rates(rs) is None:
        return None
    early, later, rho, lat, par = [], [], [], [], []
    for r in rs:
        log = [e for e in r["log"] if e["iteration"] > 0]
        share = np.array([e["operators"]["parameter"][0] / max(sum(c[0] for c in e["operators"].values()), 1)
                          for e in log])
        new = np.array([sum(c[1] for c in e["operators"].values()) for e in log], dtype=np.float64)
        cut = max(1, len(log) // 10)
        early.append(share[:cut].mean())
        later.append(share[cut:].mean() if len(share) > cut else np.nan)
        loops = np.array([e["loop"] for e in log])
        within = [x - np.array([x[loops == k].mean() for k in loops]) for x in (share, new)]
        rho.append(spearmanr(*within).statistic if all(np.ptp(w) > 0 for w in within) else np.nan)
        totals = {k: np.sum([e["operators"][k][:2] for e in log], axis=0) for k in ("latent", "parameter")}
        lat.append(100 * totals["latent"][1] / max(totals["latent"][0], 1))
        par.append(100 * totals["parameter"][1] / max(totals["parameter"][0], 1))
    rho = np.array(rho, dtype=np.float64)
    return {"early": float(np.median(early)), "later": float(np.nanmedian(later)), "rho": float(np.nanmedian(rho)),
            "rho_runs": int(np.sum(rho < 0)), "runs": len(rs), "latent_rate": float(np.median(lat)),
            "parameter_rate": float(np.median(par))}


def first_loop(rs) -> dict | None:
    """What PoMS's first loop does on the runs ``rs`` (medians over runs), or ``None`` without counts:
    ``initial``: the elites of the initial archive (the model's first training set), ``grown``: the archive's
    size at the end of the first loop, ``parameter_first`` / ``parameter_next``: the share of
    parameter-space children in the first loop and in the second (after the first retraining on the
    grown archive)."""
    kr = kind_rates(rs)
    if kr is None or "parameter" not in kr["kinds"] or kr["kinds"]["parameter"]["share"].shape[1] < 2:
        return None
    initial = [next(e["operators"]["initial"][1] for e in r["log"] if "initial" in (e["operators"] or {}))
               for r in rs]
    grown = [max(e["size"] for e in r["log"] if e["loop"] == 0) for r in rs]
    share = kr["kinds"]["parameter"]["share"]
    return {"initial": float(np.median(initial)), "grown": float(np.median(grown)),
            "parameter_first": float(np.nanmedian(share[:, 0])), "parameter_next": float(np.nanmedian(share[:, 1]))}


# ---- the diagnosis study ----

#: the labels of the reference rows as committed (the core comparison at the study's budget)
BOOK_POMS, BOOK_ISO = "book PoMS (kicker-5x.json)", "book MAPE-Iso (kicker-5x.json)"
#: the label of the book's PoMS rerun by the study's code (``diagnose-control``), the reference of every row
CONTROL = "(0) book PoMS, rerun"
#: the study's rows: (label, what the ingredient is, method, variant name of its runs); the reference rows
#: (the book's PoMS and MAPE-Iso as committed) come from the core comparison at the same budget (kicker-5x.json)
DIAGNOSIS_ROWS = (
    (CONTROL, "the book's PoMS, rerun by the study's code (fused Adam, issue 38)", "poms", "rerun"),
    ("(a) authors' bookkeeping", "unsquared threshold, latent children stored with error 0, errors never refreshed, "
     "training on the dataset of found cells",
     "poms", "authors-bookkeeping"),
    ("(b) thesis' training", "Adam at lr 1e-5, up to 2·10⁴ epochs, the slope rule", "poms", "thesis-training"),
    ("(c) thesis' loop shape", "2000 initial policies, loops of 100 × 200", "poms", "thesis-shape"),
    ("(c) MAPE-Iso, thesis' loop shape", "MAPE-Iso in the same shape, on the same seeds", "mape-iso", "thesis-shape"),
    ("(d) held-out set: the cells found first", "the elites of the cells found first held out, as the "
     "documentation said", "poms", "held-out-found"),
    ("(e) (a)-(c) together", "the authors' bookkeeping, the thesis' training and loop shape", "poms",
     "authors-bookkeeping-thesis-shape-training"),
)


def diagnosis_groups(diag_runs, core_runs, env: str = "kicker") -> dict:
    """``{label: runs by seed}``: the book's PoMS and MAPE-Iso from ``core_runs`` (the core comparison at
    the study's budget; MAPE-Iso trains no model, so a rerun gives it bit for bit) and each row of
    :data:`DIAGNOSIS_ROWS` present in ``diag_runs``."""
    pick = lambda runs, m, v: sorted((r for r in runs if (r["env"], r["method"], r["variant"]) == (env, m, v)),  # noqa: E731
                                     key=lambda r: r["seed"])
    groups = {BOOK_POMS: pick(core_runs, "poms", ""), BOOK_ISO: pick(core_runs, "mape-iso", "")}
    for label, _, method, variant in DIAGNOSIS_ROWS:
        rs = pick(diag_runs, method, variant)
        if rs:
            groups[label] = rs
    return groups


def coverage_at(r: dict, evaluations: int) -> float:
    """The run's coverage (%) at its last log entry at or before ``evaluations``."""
    ok = [e for e in r["log"] if e["evaluations"] <= evaluations]
    if not ok:
        raise ValueError(f"the run logs nothing at or before {evaluations} evaluations")
    return 100.0 * ok[-1]["coverage"]


def diagnosis_figure(groups: dict, evaluations: int):
    """Coverage against evaluations of every group (median and quartiles over the seeds), up to
    ``evaluations``: the book's PoMS and MAPE-Iso bold, the variants thin."""
    fig, axes = figure(1, 1, width=8.5, height=4.6)
    ax = axes[0, 0]
    palette = ["C0", "C1", "C2", "C3", "C4", "C5", "C6", "C7"]
    for i, (label, rs) in enumerate(groups.items()):
        end = min(evaluations, reached(rs))  # a row that stopped earlier ends there (no value held past a run's end)
        logs = [[e for e in r["log"] if e["evaluations"] <= end] for r in rs]
        grid, vals = curve(logs)
        med, lo, hi = quartiles(100.0 * vals)
        book = label.startswith("book")
        c = color("poms" if label == BOOK_POMS else "mape-iso") if book else palette[i % len(palette)]
        ax.plot(grid, med, label=f"{label} ({len(rs)})", color=c, lw=2.4 if book else 1.3,
                ls="--" if "MAPE-Iso" in label else "-")
        if len(rs) > 1:
            ax.fill_between(grid, lo, hi, color=c, alpha=0.10, lw=0)
    ax.set_xlabel("evaluations")
    ax.set_ylabel("coverage (%)")
    ax.legend(fontsize="small", ncols=2)
    return fig


#: seeds per variant of the diagnosis (its rows' design, thesislib.claims.designs.ch5): a row waits for all of them
DIAGNOSIS_SEEDS = 5


def reached(rs) -> int:
    """The evaluations every run of ``rs`` reached (the smallest of their last log entries)."""
    return int(min(r["log"][-1]["evaluations"] for r in rs))


def diagnosis_rows(table, groups: dict, evaluations: int, measured: str = "", budget=None) -> dict:
    """The diagnosis' rows into ``table``, each variant's coverage at ``evaluations`` paired by seed
    (a row whose runs stop earlier, run at the largest budget that fitted, at the evaluations they all
    reached, and its references at the same count):

    * against the MAPE-Iso of its own loop shape: A1 under that ingredient ("PoMS covers more than
      MAPE-Iso", the thesis' claim; a thesis row);
    * against the book's PoMS (:data:`CONTROL`, the rerun by the study's code, where the file holds it;
      else ``kicker-5x.json``'s): "the ingredient raises PoMS's coverage" (the book's question, not a
      thesis claim: a self-check row, shown apart and not tallied).

    ``budget``: ``(evaluations, the thesis', unit)`` of the rows (:meth:`~thesislib.claims.ClaimTable.add`);
    a row judged at fewer evaluations gets its own count in its place.

    Returns ``{label: {"median": ..., "evaluations": ..., "p_vs_poms": ..., "p_vs_iso": ...,
    "verdict_vs_poms": ..., "verdict_vs_iso": ..., "p_raises_adjusted": ...}}`` for the prose;
    ``p_raises_adjusted`` is the one-sided p that the row raises PoMS's coverage, Holm-adjusted over the
    rows (a statement that picks which rows do needs it)."""
    out = {}
    poms = CONTROL if CONTROL in groups else BOOK_POMS
    for label, _, method, variant in DIAGNOSIS_ROWS:
        if label not in groups or method != "poms":
            continue
        at = min(evaluations, reached(groups[label]))
        cov = {lab: {r["seed"]: coverage_at(r, at) for r in rs} for lab, rs in groups.items()}
        row_budget = budget if budget is None or at == evaluations else (at, *budget[1:])
        iso = "(c) MAPE-Iso, thesis' loop shape" if "shape" in variant else BOOK_ISO
        res = {"median": float(np.median(list(cov[label].values()))), "reference": poms, "evaluations": at}
        for key, ref, claim in (("iso", iso, f"A1, diagnosis {label}: PoMS covers more than MAPE-Iso on the Kicker"),
                                ("poms", poms, f"Diagnosis {label}: the ingredient raises PoMS's coverage "
                                                "above the book's PoMS on the Kicker")):
            if ref not in cov or (key == "poms" and label == poms):
                continue
            seeds = sorted(set(cov[label]) & set(cov[ref]))
            if len(seeds) < DIAGNOSIS_SEEDS:  # judged once complete, as its design declares
                continue
            a, b = [cov[label][s] for s in seeds], [cov[ref][s] for s in seeds]
            ev = claims.compare(a, b, ">", paired=True, names=(label, ref), **PCT)
            table.add(claim, "Fig. 5.3: PoMS above MAPE-Iso (Kicker: +9 % over the next best)" if key == "iso"
                      else "— (the book's question: does this ingredient close the gap?)", ev,
                      measured=f"coverage at {at:,} evaluations"
                               + (" (the largest budget that fitted)" if at < evaluations else "")
                               + f", paired by seed ({len(seeds)} seeds) against {ref}{measured}",
                      self_check=key == "poms", budget=row_budget, precomputed=True,
                      design="ch5.diagnosis-A1" if key == "iso" else "ch5.diagnosis-raises", variant="diagnose")
            res[f"p_vs_{key}"], res[f"verdict_vs_{key}"] = ev.p, ev.verdict
            res[f"median_{key}"] = float(np.median(b))
            if key == "poms":
                res["p_raises"] = ev.p if ev.lean == "thesis" else 1.0
        out[label] = res
    raises = {k: v["p_raises"] for k, v in out.items() if "p_raises" in v}
    for k, p in claims.holm(raises).items() if raises else ():
        out[k]["p_raises_adjusted"] = p
    return out
