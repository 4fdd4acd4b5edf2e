"""Chapter 4's claims rows, one function per group, for the book's own collections and for a committed study.

Each function takes per-collection numbers (lists over seeds or over collections)
and adds its rows to a :class:`~thesislib.claims.ClaimsTable`, with the same
thesis numbers and rules whatever the data's origin; ``label`` is appended to
each claim (e.g. " (precomputed, 51,000 evaluations per collection)"),
``precomputed`` and ``budget`` go to every row. The notebook calls each beside
its evidence; :func:`precomputed_rows` calls them all on a file of
:func:`thesislib.qd.studies.chapter4_files.write`.
"""

from __future__ import annotations

import numpy as np

from ... import claims
from .chapter4 import CH4_STUDIED

__all__ = ["EXPECTED_TOP", "size_after", "evaluations_to", "size_rows", "correlation_rows", "tz_rows", "training_rows", "precomputed_rows",
           "THESIS_EVALUATIONS"]

#: the thesis' evaluations per collection (§4.3.2)
THESIS_EVALUATIONS = 2e6
#: the add conditions that find the most behaviours in the thesis (Figs. 4.2-4.3)
EXPECTED_TOP = ("neighbour-different", "timing-last", "random")


def _row(table, claim, thesis, evidence, label="", **kw):
    return table.add(claim + label, thesis, evidence, **kw)


def size_rows(table, sizes: dict, evaluations: int, label: str = "", **kw) -> None:
    """Figs. 4.2-4.3: ``sizes`` ``{condition: [filled cells per seed]}`` after ``evaluations`` (the
    comparisons only for the conditions present)."""
    rest = [c for c in sizes if c not in EXPECTED_TOP]
    for c in EXPECTED_TOP:  # against each condition outside the top three (an intersection-union test)
        if c not in sizes or not rest:  # a study without the conditions the claim names
            continue
        _row(table, f"{c} discovers more behaviours than every condition outside the top three",
             "Figs. 4.2–4.3: sizes after 2e6 evaluations 4593, 4058, 4195 (others 3751–3895)",
             claims.all_of({r: claims.compare(sizes[c], sizes[r], ">", names=(c, r), fmt=".0f") for r in rest},
                           what=f"{c} against each of {len(rest)}"),
             label, measured=f"filled cells after {evaluations} evaluations", **kw)
    medians = [float(np.median(v)) for v in sizes.values()]
    _row(table, "Collections reach sizes of a few thousand cells (≈ 40 % of the Kicker grid)",
         "Fig. 4.3: 3751–4593 of 10,000 after 2e6 evaluations",
         claims.beyond_budget(evaluations, THESIS_EVALUATIONS,
                              f"{min(medians):.0f}–{max(medians):.0f} cells (medians) after {evaluations} evaluations")
         if evaluations < THESIS_EVALUATIONS else
         claims.compare(medians, 3000, ">", names=("median size", "the threshold"), fmt=".0f", per="conditions"),
         label, **kw)


def correlation_rows(table, sigma_seeds: dict, n_equal: int, label: str = "", **kw) -> None:
    """Fig. 4.4: ``sigma_seeds`` ``{condition: [σ per seed]}``, each over ``n_equal`` elites (no rows for a
    study without the neighbour conditions)."""
    if not {"neighbour-similar", "neighbour-different"} <= set(sigma_seeds):
        return
    _row(table, "neighbour-similar gives the most correlated parameters", "Fig. 4.4: σ = 0.56; the others 0.20–0.41",
         claims.best(sigma_seeds, "neighbour-similar", fmt=".2f"), label,
         measured=f"σ of the parameter correlations over {n_equal} elites of each collection", **kw)
    _row(table, "neighbour-different gives the second most correlated parameters",
         "Fig. 4.4: σ = 0.41; the others except neighbour-similar 0.20–0.27",
         claims.best({c: v for c, v in sigma_seeds.items() if c != "neighbour-similar"}, "neighbour-different",
                     fmt=".2f"), label, measured=f"σ over {n_equal} elites; against every condition but neighbour-similar",
         **kw)


def tz_rows(table, medT: dict, where: str, label: str = "", **kw) -> None:
    """Figs. 4.5-4.6: ``medT`` ``{model: {condition: [median T(z) per collection]}}``, the lists of a
    condition in the same order for every model (collections paired across models); ``where`` says
    which collections."""
    logT = {m: {c: [float(np.log10(max(v, 1e-300))) for v in vs] for c, vs in byc.items()} for m, byc in medT.items()}

    def pooled(model, conditions=CH4_STUDIED):
        return [v for c in conditions for v in logT[model][c]]

    fc, cnn, vae, lip = (pooled(m) for m in ("ae-fc", "ae-cnn", "vae", "ae-lipschitz"))
    _row(table, "AE-CNN's decoder transforms orders of magnitude (here: at least 100×) more than AE-FC's",
         "Fig. 4.5: ~50 orders of magnitude on every collection",
         claims.compare([a - b for a, b in zip(cnn, fc)], 2.0, ">", names=("log10 T_CNN/T_FC", "the threshold"),
                        fmt=".1f", per="collections"), label, measured=f"median T(z) over the latent map; {where}", **kw)
    _row(table, "The VAE's decoder is strongly divergent (here: at least 100× AE-FC's T)", "Fig. 4.6",
         claims.compare([a - b for a, b in zip(vae, fc)], 2.0, ">", names=("log10 T_VAE/T_FC", "the threshold"),
                        fmt=".1f", per="collections"), label, **kw)
    _row(table, "The Lipschitz AE's decoder is less divergent than the VAE's", "Fig. 4.6 (in between)",
         claims.compare(lip, vae, "<", paired=True, names=("log10 T Lipschitz", "VAE"), fmt=".1f", per="collections"),
         label, **kw)
    _row(table, "The Lipschitz AE's decoder is more divergent than AE-FC's", "Fig. 4.6 (in between)",
         claims.compare(lip, fc, ">", paired=True, names=("log10 T Lipschitz", "AE-FC"), fmt=".1f", per="collections"),
         label, **kw)
    _row(table, "AE-FC is contractive on neighbour-different data (T below 1)", "Figs. 4.5–4.6",
         claims.compare(logT["ae-fc"]["neighbour-different"], 0.0, "<", names=("log10 median T", "zero"), fmt=".1f",
                        per="models"), label,
         measured=f"median T = {', '.join(f'{v:.1e}' for v in medT['ae-fc']['neighbour-different'])}", **kw)
    _row(table, "AE-FC is well behaved on random and timing-last data (T within 4 orders of magnitude of 1)",
         "Figs. 4.5–4.6",
         claims.compare([abs(v) for v in pooled("ae-fc", ("timing-last", "random"))], 4.0, "<",
                        names=("|log10 median T|", "the threshold"), fmt=".1f", per="collections"), label, **kw)


def training_rows(table, relative_test: dict, label: str = "", **kw) -> None:
    """Fig. 4.7: ``relative_test`` ``{condition: [best held-out loss / first epoch's, per collection]}``."""
    _row(table, "The random-add collection trains slightly better", "Fig. 4.7",
         claims.all_of({c: claims.compare(relative_test["random"], v, "<", names=("random", c), fmt=".3f",
                                          per="collections") for c, v in relative_test.items() if c != "random"},
                       what="random against each other collection"),
         label, measured="best held-out loss / first epoch's"
         + (" (median over collections)" if any(len(v) > 1 for v in relative_test.values()) else "") + ": "
         + ", ".join(f"{c} {np.median(v):.3f}" for c, v in relative_test.items()), **kw)


def size_after(log, evaluations: int) -> int:
    """The size a collection's ``log`` (``[(evaluations, size), ...]``, one entry per iteration) records after
    ``evaluations`` (the last entry at or before it)."""
    return int(max((size for e, size in log if e <= evaluations), default=0))


def evaluations_to(log, size: int) -> int | None:
    """The evaluations after which a collection's ``log`` first records at least ``size`` elites (None: never)."""
    return next((int(e) for e, s in log if s >= size), None)


def precomputed_rows(table, entries: list[dict], name: str) -> dict:
    """Every row of chapter 4 from the collections of a committed study (``entries`` of
    :func:`thesislib.qd.studies.chapter4_files.read`), marked as precomputed at its budget; returns the per-group
    numbers it judged (for the notebook's tables)."""
    conditions = list(dict.fromkeys(e["condition"] for e in entries))
    by = {c: sorted((e for e in entries if e["condition"] == c), key=lambda e: e["seed"]) for c in conditions}
    stop = entries[0].get("stop_size")
    # sizes are compared after the same evaluations: for collections that stopped at a size, the fewest any ran
    evaluations = min(e["evaluations"] for e in entries)
    if stop is None:
        label = f" (precomputed, {evaluations:,} evaluations per collection)"
    else:
        label = (f" (precomputed, collections run until {stop:,} elites; sizes compared at {evaluations:,} "
                 "evaluations)")
    kw = dict(precomputed=True, budget=(evaluations, THESIS_EVALUATIONS, "evaluations per collection"))
    sizes = {c: [size_after(e["log"], evaluations) for e in by[c]] for c in conditions}
    size_rows(table, sizes, evaluations, label, **kw)
    # σ over the same number of elites in every collection: a stop-size study's collection that ran out of
    # budget below its stop size holds fewer, and its σ (larger on fewer elites) is left out, and said so
    n_equal = stop if stop is not None else min(e["n_equal"] for e in entries)
    short = [e for e in entries if e["n_equal"] != n_equal]
    sigma = {c: [e["sigma_equal"] for e in by[c] if e["n_equal"] == n_equal] for c in conditions}
    sigma = {c: v for c, v in sigma.items() if v}
    left_out = f"; {len(short)} collection(s) below {n_equal:,} elites left out)" if short else ")"
    correlation_rows(table, sigma, n_equal, label[:-1] + left_out, **kw)
    studied = [c for c in CH4_STUDIED if c in by and all(e["models"] for e in by[c])]
    models = sorted({m for c in studied for e in by[c] for m in e["models"]})
    out = {"sizes": sizes, "sigma": sigma, "n_equal": n_equal, "evaluations": evaluations, "studied": studied,
           "stop_size": stop}
    if stop is not None:  # what the study measures: the evaluations each collection took to hold stop elites
        out["to_stop"] = {c: [evaluations_to(e["log"], stop) for e in by[c]] for c in conditions}
    if set(("ae-fc", "ae-cnn", "vae", "ae-lipschitz")) <= set(models) and set(studied) == set(CH4_STUDIED):
        medT = {m: {c: [e["models"][m]["median_T"] for e in by[c]] for c in studied} for m in models}
        seeds = len(by[studied[0]])
        tz_rows(table, medT, f"one model per collection, {len(studied)} add conditions × {seeds} seeds ({name})",
                label, **kw)
        relative = {c: [min(e["models"]["ae-fc"]["test"]) / e["models"]["ae-fc"]["test"][0] for e in by[c]]
                    for c in studied}
        training_rows(table, relative, label, **kw)
        out.update(medT=medT, relative=relative)
    return out
