"""Chapter 4's claims rows, one function per group, for the book's own collections and for a committed study.

Each function takes per-collection numbers (lists over seeds or over collections)
and adds its rows to a :class:`~thesislib.claims.ClaimsTable`, with the same
thesis numbers and rules whatever the data's origin; ``label`` is appended to
each claim (e.g. " (precomputed, 51,000 evaluations per collection)"),
``precomputed`` and ``budget`` go to every row. The notebook calls each beside
its evidence; :func:`precomputed_rows` calls them all on a file of
:func:`thesislib.qd.studies.chapter4_files.write`.

Every row names its design, declared before the data in :mod:`thesislib.claims.designs.ch4`
(``design="ch4.<name>"``), and ``variant`` the source it judges: ``"build"`` for the notebook's own
collections, the file's name (``"large.json"``, ``"thousand.json"``) for a committed study. The
direction of each comparison, and the threshold of each row against a constant, are read from its
design, never chosen here.
"""

from __future__ import annotations

import numpy as np

from ... import claims
from ...claims import designs
from .chapter4 import CH4_STUDIED

__all__ = ["EXPECTED_TOP", "size_after", "evaluations_to", "size_rows", "correlation_rows", "tz_rows", "training_rows",
           "precomputed_rows", "THESIS_EVALUATIONS"]

#: the thesis' evaluations per collection (§4.3.2)
THESIS_EVALUATIONS = 2e6
#: the add conditions that find the most behaviours in the thesis (Figs. 4.2-4.3)
EXPECTED_TOP = ("neighbour-different", "timing-last", "random")


def _design(name: str) -> designs.Design:
    """The declared design ``ch4.<name>`` (its direction and threshold decide the row's test)."""
    return designs.get(f"ch4.{name}")


def _row(table, claim, thesis, evidence, label="", *, design: str, variant: str, **kw):
    return table.add(claim + label, thesis, evidence, design=f"ch4.{design}", variant=variant, **kw)


def size_rows(table, sizes: dict, evaluations: int, label: str = "", *, variant: str, **kw) -> None:
    """Figs. 4.2-4.3: ``sizes`` ``{condition: [filled cells per seed]}`` after ``evaluations`` (the
    comparisons only for the conditions present); ``variant``: the source (``"build"`` or a file's name)."""
    for c in EXPECTED_TOP:  # against each condition outside the top three (an intersection-union test)
        d = _design(f"sizes-{c}")
        rest = [r for r in d.rivals if r in sizes]
        if c not in sizes or not rest:  # a study without the conditions the claim names
            continue
        _row(table, f"{c} discovers more behaviours than every condition outside the top three",
             "Figs. 4.2–4.3: sizes after 2e6 evaluations 4593, 4058, 4195 (others 3751–3895)",
             claims.all_of({r: claims.compare(sizes[c], sizes[r], d.expect, names=(c, r), fmt=".0f") for r in rest},
                           what=f"{c} against each of {len(rest)}"),
             label, measured=f"filled cells after {evaluations} evaluations", design=f"sizes-{c}", variant=variant,
             **kw)
    # a number the thesis reached at 2e6 evaluations: the design is at convergence, so the table makes the row
    # "not at this scale" below that budget (the row's budget, or the table's), and judges it at the full scale
    d = _design("sizes-few-thousand")
    medians = [float(np.median(v)) for v in sizes.values()]
    _row(table, "Collections reach sizes of a few thousand cells (≈ 40 % of the Kicker grid)",
         "Fig. 4.3: 3751–4593 of 10,000 after 2e6 evaluations",
         claims.compare(medians, d.margin, d.expect, names=("median size", "the threshold"), fmt=".0f",
                        per="conditions"),
         label, measured=f"after {evaluations} evaluations per collection", design="sizes-few-thousand",
         variant=variant, **kw)


def correlation_rows(table, sigma_seeds: dict, n_equal: int, label: str = "", *, variant: str, **kw) -> None:
    """Fig. 4.4: ``sigma_seeds`` ``{condition: [σ per seed]}``, each over ``n_equal`` elites (no rows for a
    study without the neighbour conditions)."""
    if not {"neighbour-similar", "neighbour-different"} <= set(sigma_seeds):
        return
    _row(table, "neighbour-similar gives the most correlated parameters", "Fig. 4.4: σ = 0.56; the others 0.20–0.41",
         claims.best(sigma_seeds, "neighbour-similar", _design("sigma-neighbour-similar").expect, fmt=".2f"), label,
         measured=f"σ of the parameter correlations over {n_equal} elites of each collection",
         design="sigma-neighbour-similar", variant=variant, **kw)
    _row(table, "neighbour-different gives the second most correlated parameters",
         "Fig. 4.4: σ = 0.41; the others except neighbour-similar 0.20–0.27",
         claims.best({c: v for c, v in sigma_seeds.items() if c != "neighbour-similar"}, "neighbour-different",
                     _design("sigma-neighbour-different").expect, fmt=".2f"), label,
         measured=f"σ over {n_equal} elites; against every condition but neighbour-similar",
         design="sigma-neighbour-different", variant=variant, **kw)


def tz_rows(table, medT: dict, where: str, label: str = "", *, variant: str, **kw) -> None:
    """Figs. 4.5-4.6: ``medT`` ``{model: {condition: [median T(z) per collection]}}``, the lists of a
    condition in the same order for every model (collections paired across models); ``where`` says
    which collections. The thesis' "on all of the considered datasets" is judged per dataset (the
    collections of one add condition), joined by :func:`~thesislib.claims.all_of`."""
    logT = {m: {c: [float(np.log10(max(v, 1e-300))) for v in vs] for c, vs in byc.items()} for m, byc in medT.items()}

    def pooled(model, conditions=CH4_STUDIED):
        return [v for c in conditions for v in logT[model][c]]

    def per_dataset(values: dict) -> str:
        return ", ".join(f"{c} {np.median(v):.1f}" for c, v in values.items())

    fc, vae, lip = (pooled(m) for m in ("ae-fc", "vae", "ae-lipschitz"))
    d = _design("tz-cnn")  # almost 50 orders of magnitude, on every dataset
    orders = {c: [a - b for a, b in zip(logT["ae-cnn"][c], logT["ae-fc"][c])] for c in d.rivals}
    _row(table, f"AE-CNN's decoder transforms almost 50 orders of magnitude more than AE-FC's, on every dataset "
                f"(here: at least {d.margin:.0f} orders on each)",
         "§4.4, Fig. 4.5: 'a far greater transformation than the AE-FC model, by almost 50 orders of magnitude, "
         "on all of the considered datasets'",
         claims.all_of({c: claims.compare(v, d.margin, d.expect, names=("log10 T_CNN/T_FC", "the threshold"),
                                          fmt=".1f", per="collections") for c, v in orders.items()},
                       what=f"each of the {len(orders)} datasets"),
         label, measured=f"orders of magnitude of AE-CNN's T over AE-FC's (log10 T_CNN − log10 T_FC, median per "
                         f"dataset): {per_dataset(orders)}; median T(z) over the latent map; {where}",
         design="tz-cnn", variant=variant, **kw)
    d = _design("tz-vae")  # highly divergent (T >> 1), on every dataset
    vae_by = {c: logT["vae"][c] for c in d.rivals}
    _row(table, f"The VAE's decoder is highly divergent on every dataset (here: median T above 10^{d.margin:.0f}, "
                "beyond 'a few orders of magnitude around 1', on each)",
         "§4.4, Fig. 4.6: 'the learned decoder imposes a highly divergent mapping, when using any of the "
         "considered datasets'",
         claims.all_of({c: claims.compare(v, d.margin, d.expect, names=("log10 median T", "the threshold"),
                                          fmt=".1f", per="collections") for c, v in vae_by.items()},
                       what=f"each of the {len(vae_by)} datasets"),
         label, measured=f"orders of magnitude of the VAE's T (log10 median T, median per dataset): "
                         f"{per_dataset(vae_by)}", design="tz-vae", variant=variant, **kw)
    _row(table, "The Lipschitz AE's decoder is less divergent than the VAE's", "Fig. 4.6 (in between)",
         claims.compare(lip, vae, _design("tz-lipschitz-vae").expect, paired=True, names=("log10 T Lipschitz", "VAE"),
                        fmt=".1f", per="collections"),
         label, design="tz-lipschitz-vae", variant=variant, **kw)
    _row(table, "The Lipschitz AE's decoder is more divergent than AE-FC's", "Fig. 4.6 (in between)",
         claims.compare(lip, fc, _design("tz-lipschitz-fc").expect, paired=True, names=("log10 T Lipschitz", "AE-FC"),
                        fmt=".1f", per="collections"),
         label, design="tz-lipschitz-fc", variant=variant, **kw)
    d = _design("tz-fc-contractive")
    _row(table, "AE-FC is contractive on neighbour-different data (T below 1)", "Figs. 4.5–4.6",
         claims.compare(logT["ae-fc"]["neighbour-different"], d.margin, d.expect, names=("log10 median T", "zero"),
                        fmt=".1f", per="models"), label,
         measured=f"median T = {', '.join(f'{v:.1e}' for v in medT['ae-fc']['neighbour-different'])}",
         design="tz-fc-contractive", variant=variant, **kw)
    d = _design("tz-fc-well-behaved")
    _row(table, "AE-FC is well behaved on random and timing-last data (T within 4 orders of magnitude of 1)",
         "Figs. 4.5–4.6",
         claims.compare([abs(v) for v in pooled("ae-fc", ("timing-last", "random"))], d.margin, d.expect,
                        names=("|log10 median T|", "the threshold"), fmt=".1f", per="collections"), label,
         design="tz-fc-well-behaved", variant=variant, **kw)


def training_rows(table, relative_test: dict, label: str = "", *, variant: str, **kw) -> None:
    """Fig. 4.7: ``relative_test`` ``{condition: [best held-out loss / first epoch's, per collection]}``."""
    d = _design("training-random")
    _row(table, "The random-add collection trains slightly better", "Fig. 4.7",
         claims.all_of({c: claims.compare(relative_test["random"], relative_test[c], d.expect, names=("random", c),
                                          fmt=".3f", per="collections") for c in d.rivals if c in relative_test},
                       what="random against each other collection"),
         label, measured="best held-out loss / first epoch's"
         + (" (median over collections)" if any(len(v) > 1 for v in relative_test.values()) else "") + ": "
         + ", ".join(f"{c} {np.median(v):.3f}" for c, v in relative_test.items()),
         design="training-random", variant=variant, **kw)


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
    numbers it judged (for the notebook's tables). The rows are of the designs' variant ``name`` (the
    file's name: ``"large.json"``, ``"thousand.json"``), whose seeds the designs declare."""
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
    kw = dict(precomputed=True, budget=(evaluations, THESIS_EVALUATIONS, "evaluations per collection"), variant=name)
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
