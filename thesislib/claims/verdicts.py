"""The verdict rules: how a row's numbers become "holds", "inconclusive", "undecidable", "not at this scale" or
"contradicted".

Every chapter judges its claims with these functions, so that every row follows
the same written rules, symmetric in the two directions (the book's
reproduction page shows them):

* :func:`compare`: a direction between per-seed numbers (or paired units), by
  an exact one-sided permutation test (:mod:`thesislib.claims.statistics`) of
  the direction the data lean: *holds* if that is the thesis' direction and
  significant at :data:`ALPHA`, *contradicted* if it is the opposite direction
  and significant, *inconclusive* otherwise (with the way it leans, its p-value
  and what would decide it), or *undecidable* when the design (its seeds or
  pairs) cannot reach :data:`ALPHA` at all, whatever the data. Testing whichever
  way the data lean at 0.05 makes the two verdicts together a two-sided test at
  level 2 x :data:`ALPHA` (0.10): each verdict alone errs at most 5 % of the time;
* :func:`all_of` / :func:`best`: a claim made of several comparisons, e.g. "one
  method beats each other": holds if every part holds (an intersection-union
  test, its p the largest), contradicted if a part is contradicted after Holm's
  adjustment over the parts (one rival beating the method at an unadjusted 0.05
  among several is no evidence against the claim), its p the adjusted one;
* :func:`similar`: an equivalence claim within a stated tolerance (two one-sided
  tests); lacking power is inconclusive, never holds;
* :func:`exact`: a deterministic check;
* :func:`beyond_budget`: a claim about a number, or a convergence, at a budget
  this run does not reach (``compare(..., budget=...)`` does the same for a
  comparison): *not at this scale*, whatever the run leans to.

Each returns an :class:`Evidence`, which :class:`~thesislib.claims.table.ClaimsTable` turns into a row.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .statistics import inverse_binomial, permutation_p_signed, permutation_p_unpaired

__all__ = ["VERDICTS", "ALPHA", "Evidence", "compare", "all_of", "best", "similar", "exact", "beyond_budget",
           "seeds_needed", "holm", "significant", "decide"]

VERDICTS = ("holds", "inconclusive", "undecidable", "not at this scale", "contradicted")
#: significance level of every one-sided test, whatever the seeds allow (never raised to their smallest p)
ALPHA = 0.05
_EXPECT = {">": 1, "<": -1}
#: exact p-values are sums of float probabilities: a p of exactly ALPHA may come out a rounding above it
_ROUNDING = 1e-12


def significant(p: float) -> bool:
    """Whether a p-value reaches :data:`ALPHA` (up to float rounding of an exact p)."""
    return p <= ALPHA + _ROUNDING


def decide(lean: str, p_thesis: float, p_other: float, p_min: float, beyond: bool = False) -> str:
    """The verdict of one comparison, from the direction the data lean (``"thesis"``, ``"other"`` or
    ``"none"``), the one-sided p of each direction and the smallest p the design can reach; ``beyond``:
    the claim is about a budget this run does not reach. The wording is :func:`compare`'s."""
    if beyond:
        return "not at this scale"
    if lean == "thesis" and significant(p_thesis):
        return "holds"
    if lean == "other" and significant(p_other):
        return "contradicted"
    return "inconclusive" if significant(p_min) else "undecidable"


@dataclass(frozen=True)
class Evidence:
    """What a verdict rests on: the verdict, the rule that gave it, seeds, spread and p-value.

    Made by :func:`compare` (per-seed numbers) or :func:`exact` (a deterministic check). ``lean`` is
    the direction of the measured difference: ``"thesis"``, ``"other"`` or ``"none"`` (``""`` for an
    exact check); ``p`` is the one-sided p-value of that direction; ``p_min`` the smallest p the
    row's design (its seeds or pairs) can reach, whatever the data (0 for an exact check, ``None``
    for a number at a budget); a design whose ``p_min`` exceeds :data:`ALPHA` is *undecidable*.
    """

    verdict: str
    rule: str
    summary: str
    seeds: str = "exact"
    spread: str = ""
    p: float | None = None
    n: int = 0
    lean: str = ""
    p_min: float | None = None
    parts: int = 1  # comparisons joined (all_of / best), for the design check

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict must be one of {', '.join(VERDICTS)}; got {self.verdict!r}")


def exact(passed, detail: str = "") -> Evidence:
    """An exact check (a computation with no seed to vary): ``"holds"`` if ``passed``, else ``"contradicted"``.

    Args:
        passed: the outcome of the check (a bool or numpy bool).
        detail: the measured numbers, shown in the row.
    """
    if not isinstance(passed, (bool, np.bool_)):
        raise ValueError(f"passed must be a bool (the outcome of an exact check); got {type(passed).__name__}")
    ok = bool(passed)
    return Evidence("holds" if ok else "contradicted", "exact check " + ("passed" if ok else "failed"), str(detail),
                    p_min=0.0)


def beyond_budget(run_budget, thesis_budget, detail: str = "", what: str = "evaluations") -> Evidence:
    """A claim about an absolute number the thesis reached at its budget (e.g. a collection's size
    after 2e6 evaluations), measured by a run with a smaller budget: ``"not at this scale"``.

    Comparisons between methods go through :func:`compare`; this is only for numbers that grow
    with the budget, where a smaller run cannot confirm or refute the thesis' value.

    Raises:
        ValueError: if ``run_budget`` is not smaller than ``thesis_budget`` (then judge with
            :func:`compare` against the thesis' number instead) or either is not positive.
    """
    try:
        run, thesis = float(run_budget), float(thesis_budget)
    except (TypeError, ValueError):
        raise ValueError(f"run_budget and thesis_budget must be numbers; "
                         f"got {run_budget!r}, {thesis_budget!r}") from None
    if not (run > 0 and thesis > 0):
        raise ValueError(f"run_budget and thesis_budget must be positive; got {run_budget!r}, {thesis_budget!r}")
    if run >= thesis:
        raise ValueError(f"run_budget ({run:g}) is not below thesis_budget ({thesis:g}): judge the number with "
                         "claims.compare against the thesis' value")
    return Evidence("not at this scale", f"a number the thesis reached with {thesis:.3g} {what}; this run had "
                    f"{run:.3g} ({run / thesis:.1%} of it)", str(detail), seeds="budget")


def _values(name: str, x) -> np.ndarray:
    try:
        arr = np.asarray(x, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numbers (one per seed); got {x!r}") from None
    if arr.size == 0:
        raise ValueError(f"{name} is empty: give one number per seed")
    return arr


def _fmt(v: float, fmt: str, unit: str) -> str:
    if math.isinf(v):
        return ("" if v > 0 else "−") + "∞"
    text = f"{v:{fmt}}"
    if text.startswith("-") and not any(ch.isdigit() and ch != "0" for ch in text):
        text = text[1:]  # "-0", "-0.0": a negative number rounded to zero
    return text + unit


def _count(n: int, per: str) -> str:
    return f"{n} {per[:-1] if n == 1 and per.endswith('s') else per}"


def seeds_needed(paired: bool, alpha: float = ALPHA) -> int:
    """The fewest seeds (per side; pairs if ``paired``) whose exact test can reach ``p <= alpha``:
    3 + 3 unpaired (p = 1/20 at perfect separation), 5 paired or against a constant (p = 1/32)."""
    n = 1
    while (0.5**n if paired else 1.0 / math.comb(2 * n, n)) > alpha + _ROUNDING:
        n += 1
    return n


def _leans(lean: str, p: float) -> str:
    way = {"thesis": "leans the thesis' way", "other": "leans the other way", "none": "no difference"}[lean]
    return f"{way}, p = {p:.2g} (one-sided)"


def _undecided(lean: str, p: float, p_min: float, n: int, per: str, paired: bool, constant: bool = False) -> str:
    if not significant(p_min):
        unit = " pairs" if paired and not constant else (" seeds" if constant else " per side")
        need = (f"undecidable at this design: {_count(n, per)} cannot reach p ≤ {ALPHA:g} (smallest possible "
                f"p = {p_min:.2g}); {seeds_needed(paired or constant)}{unit} can")
    else:
        need = "more seeds, or a larger budget, would decide it"
    return f"{_leans(lean, p)}, needs ≤ {ALPHA:g}; {need}"


def _signed_numbers(A, B, constant: bool, names, unit: str, fmt: str, per: str) -> tuple:
    """:func:`compare`'s numbers for pairs (or against a constant): ``(d, n, p_up, p_down, p_min,
    spread, seeds, summary, dropped)``, the signed-rank test on the per-pair differences."""
    if constant:
        if np.isnan(B[0]):
            raise ValueError("b is NaN: the constant to compare against must be a number")
        B = np.full(A.size, B[0])
    keep = ~(np.isnan(A) | np.isnan(B))
    dropped = int((~keep).sum())
    A, B = A[keep], B[keep]
    if A.size == 0:
        raise ValueError("a has no number that is not NaN (with b): nothing to judge")
    with np.errstate(invalid="ignore"):
        diffs = A - B
    diffs = np.where(np.isnan(diffs), 0.0, diffs)  # inf - inf: a tie
    d = float(np.median(diffs))
    n = int(diffs.size)
    p_up, p_down, p_min = permutation_p_signed(diffs)
    spread = f"{names[0]} − {names[1]} per {per[:-1] if per.endswith('s') else per}: " \
             f"{_fmt(float(diffs.min()), fmt, unit)} to {_fmt(float(diffs.max()), fmt, unit)}"
    seeds = _count(n, per) + (" (paired)" if not constant else "")
    if constant:
        med_a = float(np.median(A))
        summary = (f"{names[0]} {_fmt(med_a, fmt, unit)} (range {_fmt(float(A.min()), fmt, unit)}–"
                   f"{_fmt(float(A.max()), fmt, unit)}) vs {names[1]} {_fmt(float(B[0]), fmt, unit)}")
    else:
        summary = (f"{names[0]} {_fmt(float(np.median(A)), fmt, unit)} vs {names[1]} "
                   f"{_fmt(float(np.median(B)), fmt, unit)}; median difference {_fmt(d, fmt, unit)}")
    return d, n, p_up, p_down, p_min, spread, seeds, summary, dropped


def _unpaired_numbers(A, B, names, unit: str, fmt: str, per: str) -> tuple:
    """:func:`compare`'s numbers for two independent samples (the same tuple as :func:`_signed_numbers`),
    the permutation test on the pooled ranks."""
    na_a, na_b = np.isnan(A), np.isnan(B)
    dropped = int(na_a.sum() + na_b.sum())
    A, B = A[~na_a], B[~na_b]
    if A.size == 0 or B.size == 0:
        raise ValueError(f"{'a' if A.size == 0 else 'b'} has no number that is not NaN: nothing to judge")
    ma, mb = float(np.median(A)), float(np.median(B))
    with np.errstate(invalid="ignore"):
        d = ma - mb
    d = 0.0 if np.isnan(d) else float(d)
    n = int(min(A.size, B.size))
    p_up, p_down, p_min = permutation_p_unpaired(A, B)
    spread = f"ranges {_range(A, fmt, unit)} vs {_range(B, fmt, unit)}"
    seeds = f"{A.size} vs {_count(B.size, per)}" if A.size != B.size else f"{_count(A.size, per)} each"
    summary = f"{names[0]} {_fmt(ma, fmt, unit)} vs {names[1]} {_fmt(mb, fmt, unit)} (medians)"
    return d, n, p_up, p_down, p_min, spread, seeds, summary, dropped


def compare(a, b, expect: str, *, paired: bool = False, names: tuple[str, str] = ("a", "b"), unit: str = "",
            fmt: str = ".3g", per: str = "seeds", budget: tuple | None = None) -> Evidence:
    """Judge the claim "``a`` ``expect`` ``b``" from per-seed numbers, by the book's verdict rules.

    ``a`` and ``b`` hold one number per seed (``b`` may be a single number: a constant
    such as a thesis value, or the result of a deterministic method). The difference
    ``d`` is ``median(a) - median(b)`` (unpaired) or the median of the per-seed
    differences ``a_i - b_i`` (``paired=True``, or ``b`` a constant). The p-values are
    one-sided and exact: a permutation test on the pooled ranks (unpaired; the
    Mann-Whitney-Wilcoxon statistic) or a sign-flip test on the signed ranks (paired or
    against a constant; the Wilcoxon signed-rank statistic). *Significant* means
    ``p <= ALPHA`` (0.05), whatever the smallest p the seeds allow.

    * ``"holds"``: ``d`` in the thesis' direction, significant.
    * ``"contradicted"``: ``d`` in the other direction, significant by the same rule.
    * ``"inconclusive"``: neither; the rule says which way it leans, the p-value of
      that way, and what would decide it (more seeds, or more budget).
    * ``"undecidable"``: neither, and the design cannot reach ``ALPHA`` whatever the data (e.g.
      1 seed a side, or 4 pairs: the smallest p they allow is above 0.05); the rule names the seeds
      it needs. Such rows are counted apart from the inconclusive ones.
    * ``"not at this scale"``: only with ``budget=(run, thesis)`` and ``run < thesis``,
      for a claim about a state the thesis reached at its budget (a convergence, a count
      at trial 50): the run's lean and p are shown, but cannot confirm or refute it.

    Args:
        a, b: per-seed numbers (NaN values are dropped and counted; ``inf`` is allowed).
        expect: ``">"`` (the thesis says ``a`` is larger) or ``"<"``.
        paired: ``a[i]`` and ``b[i]`` come from the same seed (e.g. the same initial population).
        names: labels of ``a`` and ``b`` in the summary.
        unit, fmt: how numbers are printed (``fmt`` is a format spec).
        per: what one number is a run of ("seeds", "collections", ...).
        budget: ``(run, thesis)`` or ``(run, thesis, what)``: the budget of this run and the one
            the claim is about (``what``: its unit, default "evaluations").

    Returns:
        an :class:`Evidence` with the verdict, the rule that gave it, the medians and
        ranges, the seed counts, the p-value and the lean.
    """
    if expect not in _EXPECT:
        raise ValueError(f"expect must be one of {', '.join(map(repr, _EXPECT))}; got {expect!r}")
    if len(names) != 2:
        raise ValueError(f"names must be two labels (for a and b); got {names!r}")
    short = _short_budget(budget)
    A = _values("a", a)
    constant = np.ndim(b) == 0
    B = _values("b", b)
    if paired and not constant and A.size != B.size:
        raise ValueError(f"paired comparison needs as many numbers in a as in b; got {A.size} and {B.size}")
    sign = _EXPECT[expect]
    numbers = (_signed_numbers(A, B, constant, names, unit, fmt, per) if paired or constant
               else _unpaired_numbers(A, B, names, unit, fmt, per))
    d, n, p_up, p_down, p_min, spread, seeds, summary, dropped = numbers
    if dropped:
        seeds += f", {dropped} NaN dropped"
    p_thesis, p_other = (p_up, p_down) if sign > 0 else (p_down, p_up)
    lean = "thesis" if sign * d > 0 else ("other" if sign * d < 0 else "none")
    if lean == "none":  # a zero median difference: the ranks may still lean one way
        lean = "thesis" if p_thesis < p_other else ("other" if p_other < p_thesis else "none")
    p = p_other if lean == "other" else p_thesis
    verdict = decide(lean, p_thesis, p_other, p_min, beyond=bool(short))
    rule = {"not at this scale": lambda: f"{short}; here it {_leans(lean, p)}",
            "holds": lambda: f"the thesis' direction, p = {p_thesis:.2g} ≤ {ALPHA:g} (one-sided)",
            "contradicted": lambda: f"the other direction, p = {p_other:.2g} ≤ {ALPHA:g} (one-sided)",
            }.get(verdict, lambda: _undecided(lean, p, p_min, n, per, paired, constant))()
    return Evidence(verdict, rule, f"{summary}; {spread}", seeds=seeds, spread=spread, p=float(p), n=n, lean=lean,
                    p_min=float(p_min))


def _short_budget(budget) -> str:
    """The rule text of a claim at a budget this run does not reach ("" if it does, or no budget is given)."""
    if budget is None:
        return ""
    try:
        run, thesis, *rest = budget
        run, thesis = float(run), float(thesis)
        what = str(rest[0]) if rest else "evaluations"
    except (TypeError, ValueError):
        raise ValueError(f"budget must be (run, thesis) or (run, thesis, what) numbers; got {budget!r}") from None
    if not (run > 0 and thesis > 0):
        raise ValueError(f"budget must be positive numbers; got {budget!r}")
    if run >= thesis:
        return ""
    return f"a claim at {thesis:.3g} {what}; this run had {run:.3g} ({run / thesis:.1%} of it)"


def _range(x: np.ndarray, fmt: str, unit: str) -> str:
    return f"{_fmt(float(x.min()), fmt, unit)}–{_fmt(float(x.max()), fmt, unit)}"


def holm(p_values: dict) -> dict:
    """Holm's step-down adjustment of ``{label: p}`` (each p in [0, 1]): ``{label: adjusted p}``, so that
    rejecting every adjusted p <= ALPHA keeps the chance of any false rejection at most ALPHA."""
    order = sorted(p_values, key=lambda k: p_values[k])
    m, running, out = len(order), 0.0, {}
    for i, k in enumerate(order):
        running = max(running, min(1.0, (m - i) * float(p_values[k])))
        out[k] = running
    return out


def all_of(parts: dict, *, what: str = "every part") -> Evidence:
    """A claim that holds only if each of ``parts`` (``{label: Evidence}``, from :func:`compare` or
    :func:`similar`) holds. *holds* if every part holds (an intersection-union test: its p, the largest
    of theirs, is then <= ALPHA); *contradicted* if a part is contradicted after Holm's adjustment over
    the parts (:func:`holm`; a part not contradicted counts with p = 1), its p the smallest adjusted
    one; *not at this scale* if any part is and none is contradicted; *undecidable* if the design can
    reach neither verdict (a part cannot hold, and no part could be contradicted after Holm's
    adjustment: ``len(parts)`` times its smallest p exceeds ALPHA); otherwise *inconclusive*, naming
    the weakest part (and any part contradicted before the adjustment, with both p-values).

    So with parts of one distribution the claim holds in at most ALPHA of the cases (every part must)
    and is contradicted in at most ALPHA of them (Holm bounds the chance that any part is)."""
    if not parts:
        raise ValueError("parts is empty: give at least one comparison")
    bad = [k for k, v in parts.items() if not isinstance(v, Evidence)]
    if bad:
        raise ValueError(f"parts must be Evidence from claims.compare; {bad[0]!r} is {type(parts[bad[0]]).__name__}")
    verdicts = {k: v.verdict for k, v in parts.items()}
    thesis_side = [v.p for v in parts.values() if v.lean == "thesis" and v.p is not None]
    adjusted = holm({k: (v.p if v.verdict == "contradicted" and v.p is not None else 1.0) for k, v in parts.items()})
    against = [k for k, v in verdicts.items() if v == "contradicted" and significant(adjusted[k])]
    unadjusted = [k for k, v in verdicts.items() if v == "contradicted" and k not in against]
    floors = [v.p_min for v in parts.values() if v.p_min is not None]
    p_min = max(floors) if len(floors) == len(parts) else None  # the smallest p of "holds": every part's
    cannot_hold = any(v.p_min is not None and not significant(v.p_min) for v in parts.values())
    cannot_refute = all(v.p_min is not None and not significant(len(parts) * v.p_min) for v in parts.values())
    if all(v == "holds" for v in verdicts.values()):
        p = max(v.p for v in parts.values())
        verdict, rule = "holds", f"{what}: each holds; largest p = {p:.2g} ≤ {ALPHA:g} (intersection-union)"
    elif against:
        p = min(adjusted[k] for k in against)
        verdict, rule = "contradicted", (f"contradicted against {', '.join(against)}: Holm-adjusted p = {p:.2g} ≤ "
                                         f"{ALPHA:g} over {len(parts)} comparisons ({parts[against[0]].rule})")
    elif unadjusted and not any(v == "not at this scale" for v in verdicts.values()):
        k = min(unadjusted, key=lambda k: adjusted[k])
        p = adjusted[k]
        verdict, rule = "inconclusive", (f"leans against {k} (p = {parts[k].p:.2g} one-sided, Holm-adjusted over "
                                         f"{len(parts)} comparisons {p:.2g} > {ALPHA:g})")
    elif any(v == "not at this scale" for v in verdicts.values()):
        p = max(thesis_side) if thesis_side else 1.0
        verdict, rule = "not at this scale", next(v.rule for v in parts.values() if v.verdict == "not at this scale")
    else:
        weakest = max((k for k in parts if verdicts[k] != "holds"), key=lambda k: (parts[k].lean != "thesis",
                                                                                    parts[k].p))
        p = parts[weakest].p
        if cannot_hold and cannot_refute:
            verdict, rule = "undecidable", (f"undecidable at this design: no part can reach p ≤ {ALPHA:g} (after "
                                            f"Holm's adjustment over {len(parts)}); against {weakest}: "
                                            f"{parts[weakest].rule}")
        else:
            verdict, rule = "inconclusive", f"not yet against {weakest}: {parts[weakest].rule}"
    lean = "thesis" if all(v.lean == "thesis" for v in parts.values()) else \
        ("other" if any(v.lean == "other" for v in parts.values()) else "none")
    summary = "; ".join(f"vs {k}: {v.summary.split(';')[0]} (p = {v.p:.2g})" for k, v in parts.items())
    first = next(iter(parts.values()))
    return Evidence(verdict, rule, summary, seeds=first.seeds, spread="", p=float(p),
                    n=min(v.n for v in parts.values()), lean=lean, p_min=p_min, parts=len(parts))


def best(values: dict, claimed: str, expect: str = ">", **options) -> Evidence:
    """"``claimed`` is the best (``expect=">"``: highest; ``"<"``: lowest) of ``values``" (``{name:
    per-seed numbers}``): :func:`compare` of ``claimed`` against each other entry, joined by
    :func:`all_of`. ``options`` go to :func:`compare` (``paired``, ``unit``, ``fmt``, ``budget``...)."""
    if claimed not in values:
        raise ValueError(f"claimed {claimed!r} is not one of {', '.join(values)}")
    if len(values) < 2:
        raise ValueError("best needs at least two entries in values")
    parts = {k: compare(values[claimed], v, expect, names=(claimed, k), **options)
             for k, v in values.items() if k != claimed}
    return all_of(parts, what=f"{claimed} against each other method")


def similar(a, b, tolerance: float, *, names: tuple[str, str] = ("a", "b"), unit: str = "", fmt: str = ".3g",
            per: str = "seeds", relative: bool = True, budget: tuple | None = None) -> Evidence:
    """Judge the claim "``a`` performs like ``b``", within ``tolerance``, by an equivalence test.

    The margin is ``delta = tolerance * |median(b)|`` (``relative=True``) or ``tolerance`` itself.
    Two one-sided exact tests (TOST, with the statistics of :func:`compare`) ask whether ``a`` is
    above ``b - delta`` and below ``b + delta``:

    * ``"holds"``: both significant at ``ALPHA`` (the p shown is the larger of the two);
    * ``"contradicted"``: ``a`` significantly above ``b + delta`` or below ``b - delta``;
    * ``"inconclusive"``: neither (lacking power never holds);
    * ``"undecidable"``: neither, and too few seeds to show equivalence or a difference at all;
    * ``"not at this scale"``: with ``budget=(run, thesis)`` below the claim's budget.

    Args:
        a, b: per-seed numbers (NaN dropped and counted); ``b`` may be one number (a constant).
        tolerance: the margin, relative to ``median(b)`` (e.g. 0.1 for 10 %) or absolute.
    """
    try:
        tol = float(tolerance)
    except (TypeError, ValueError):
        raise ValueError(f"tolerance must be a number; got {tolerance!r}") from None
    if not tol > 0:
        raise ValueError(f"tolerance must be positive (e.g. 0.1 for 10 %); got {tolerance!r}")
    if len(names) != 2:
        raise ValueError(f"names must be two labels (for a and b); got {names!r}")
    short = _short_budget(budget)
    constant = np.ndim(b) == 0
    A, B = _values("a", a), _values("b", b)
    dropped = int(np.isnan(A).sum() + np.isnan(B).sum())
    A, B = A[~np.isnan(A)], B[~np.isnan(B)]
    if A.size == 0 or B.size == 0:
        raise ValueError(f"{'a' if A.size == 0 else 'b'} has no number that is not NaN: nothing to judge")
    ma, mb = float(np.median(A)), float(np.median(B))
    delta = tol * abs(mb) if relative else tol
    margin = f"±{tol:.0%} of {names[1]}" if relative else f"±{_fmt(tol, fmt, unit)}"
    if constant:
        def test(shift):  # p(a - (b + shift) > 0), p(a - (b + shift) < 0)
            return permutation_p_signed(A - (B[0] + shift))[:2]
        p_min = 0.5**A.size
        seeds = _count(A.size, per)
        spread = f"range {_range(A, fmt, unit)}"
    else:
        def test(shift):
            return permutation_p_unpaired(A, B + shift)[:2]
        p_min = inverse_binomial(A.size + B.size, A.size)
        seeds = f"{A.size} vs {_count(B.size, per)}" if A.size != B.size else f"{_count(A.size, per)} each"
        spread = f"ranges {_range(A, fmt, unit)} vs {_range(B, fmt, unit)}"
    if dropped:
        seeds += f", {dropped} NaN dropped"
    above_low, below_low = test(-delta)  # a > b - delta ; a < b - delta
    above_high, below_high = test(+delta)  # a > b + delta ; a < b + delta
    p_equiv = max(above_low, below_high)
    p_out = min(below_low, above_high)
    d = ma - mb
    lean = "thesis" if abs(d) <= delta else "other"
    n = int(A.size if constant else min(A.size, B.size))
    if short:
        verdict, rule, p = "not at this scale", f"{short}; here the medians differ by {_fmt(d, fmt, unit)} " \
                                                f"(margin {margin})", p_equiv
    elif significant(p_equiv):
        verdict, rule, p = "holds", f"equivalent within {margin}: both one-sided p ≤ {p_equiv:.2g} ≤ {ALPHA:g}", p_equiv
    elif significant(p_out):
        side = "above" if above_high <= below_low else "below"
        verdict, rule, p = "contradicted", (f"{names[0]} significantly {side} the margin {margin} "
                                            f"(p = {p_out:.2g})"), p_out
    else:
        undecidable = not significant(p_min)
        need = (f"; undecidable at this design: {_count(n, per)} cannot show it (smallest possible p = {p_min:.2g})"
                if undecidable else "; more seeds would decide it")
        where = "within" if lean == "thesis" else "outside"
        verdict, rule, p = ("undecidable" if undecidable else "inconclusive"), \
            f"medians {where} the margin {margin}, equivalence p = {p_equiv:.2g}{need}", p_equiv
    summary = (f"{names[0]} {_fmt(ma, fmt, unit)} vs {names[1]} {_fmt(mb, fmt, unit)}"
               f"{'' if constant else ' (medians)'}; margin {margin} = {_fmt(delta, fmt, unit)}")
    return Evidence(verdict, rule, f"{summary}; {spread}", seeds=seeds, spread=spread, p=float(p), n=n, lean=lean,
                    p_min=float(p_min))
