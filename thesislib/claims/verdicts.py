"""The verdict rules: how a row's numbers become "holds", "holds weakly", "not at this scale" or "contradicted".

Every chapter judges its claims with these functions, so that every row follows
the same written rules (the book's reproduction page shows them):

* :func:`compare`: a direction between per-seed numbers (or paired units), by
  an exact one-sided permutation test (:mod:`thesislib.claims.statistics`);
* :func:`similar`: two numbers within a stated tolerance;
* :func:`exact`: a deterministic check;
* :func:`beyond_budget`: a number the thesis reached at a budget this run does not have.

Each returns an :class:`Evidence`, which :class:`~thesislib.claims.table.ClaimsTable` turns into a row.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .statistics import permutation_p_signed, permutation_p_unpaired

__all__ = ["VERDICTS", "ALPHA", "MIN_SEEDS", "Evidence", "compare", "similar", "exact", "beyond_budget"]

VERDICTS = ("holds", "holds weakly", "not at this scale", "contradicted")
#: significance level of the one-sided permutation tests, unless the seeds cannot reach it
ALPHA = 0.05
#: seeds needed (on each side of a comparison) before a direction can "hold"
MIN_SEEDS = 3
_EXPECT = {">": 1, "<": -1}


@dataclass(frozen=True)
class Evidence:
    """What a verdict rests on: the verdict, the rule that gave it, seeds, spread and p-value.

    Made by :func:`compare` (per-seed numbers) or :func:`exact` (a deterministic check).
    """

    verdict: str
    rule: str
    summary: str
    seeds: str = "exact"
    spread: str = ""
    p: float | None = None
    n: int = 0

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
    return Evidence("holds" if ok else "contradicted", "exact check " + ("passed" if ok else "failed"), str(detail))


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
        raise ValueError(f"run_budget and thesis_budget must be numbers; got {run_budget!r}, {thesis_budget!r}") from None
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


def compare(a, b, expect: str, *, paired: bool = False, names: tuple[str, str] = ("a", "b"), unit: str = "",
            fmt: str = ".3g", at_scale: str | None = None, per: str = "seeds") -> Evidence:
    """Judge the claim "``a`` ``expect`` ``b``" from per-seed numbers, by the book's verdict rules.

    ``a`` and ``b`` hold one number per seed (``b`` may be a single number: a constant
    such as a thesis value, or the result of a deterministic method). The difference
    ``d`` is ``median(a) - median(b)`` (unpaired) or the median of the per-seed
    differences ``a_i - b_i`` (``paired=True``, or ``b`` a constant). The p-value is
    one-sided and exact: a permutation test on the pooled ranks (unpaired; the
    Mann-Whitney statistic) or a sign-flip test on the signed ranks (paired or
    against a constant; the Wilcoxon statistic). *Significant* means
    ``p <= max(ALPHA, p_min)``, where ``p_min`` is the smallest p-value the seeds
    allow (0.05 for 3 + 3 seeds, 0.125 for 3 paired seeds).

    * ``"holds"``: ``d`` in the thesis' direction, at least :data:`MIN_SEEDS` seeds
      (on each side), and significant.
    * ``"holds weakly"``: ``d`` in the thesis' direction otherwise (not significant, or
      fewer seeds).
    * ``"not at this scale"``: ``d`` is zero or goes the other way, but not
      significantly, and within the seeds' spread (the two seed ranges overlap; paired:
      the range of the differences contains 0), *and* ``at_scale`` names the evidence
      (a larger run, or the thesis' own figure) that the gap appears only at a larger scale.
    * ``"contradicted"``: ``d`` is zero or goes the other way in every other case, in
      particular whenever the other direction is significant.

    Args:
        a, b: per-seed numbers (NaN values are dropped and counted; ``inf`` is allowed).
        expect: ``">"`` (the thesis says ``a`` is larger) or ``"<"``.
        paired: ``a[i]`` and ``b[i]`` come from the same seed.
        names: labels of ``a`` and ``b`` in the summary.
        unit, fmt: how numbers are printed (``fmt`` is a format spec).
        at_scale: why a larger scale would show the thesis' direction (None: nothing does).
        per: what one number is a run of ("seeds", "collections", ...).

    Returns:
        an :class:`Evidence` with the verdict, the rule that gave it, the medians and
        ranges, the seed counts and the p-value.
    """
    if expect not in _EXPECT:
        raise ValueError(f"expect must be one of {', '.join(map(repr, _EXPECT))}; got {expect!r}")
    if at_scale is not None and not str(at_scale).strip():
        raise ValueError("at_scale must name the evidence for a scale effect (a larger run, a thesis figure) or be None")
    if len(names) != 2:
        raise ValueError(f"names must be two labels (for a and b); got {names!r}")
    A = _values("a", a)
    constant = np.ndim(b) == 0
    B = _values("b", b)
    if paired and not constant and A.size != B.size:
        raise ValueError(f"paired comparison needs as many numbers in a as in b; got {A.size} and {B.size}")
    sign = _EXPECT[expect]
    dropped = 0
    if paired or constant:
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
        overlap = bool(diffs.min() <= 0 <= diffs.max())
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
    else:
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
        overlap = bool(max(A.min(), B.min()) <= min(A.max(), B.max()))
        rng = lambda x: f"{_fmt(float(x.min()), fmt, unit)}–{_fmt(float(x.max()), fmt, unit)}"  # noqa: E731
        spread = f"ranges {rng(A)} vs {rng(B)}"
        seeds = f"{A.size} vs {_count(B.size, per)}" if A.size != B.size else f"{_count(A.size, per)} each"
        summary = f"{names[0]} {_fmt(ma, fmt, unit)} vs {names[1]} {_fmt(mb, fmt, unit)} (medians)"
    if dropped:
        seeds += f", {dropped} NaN dropped"
    p_thesis, p_other = (p_up, p_down) if sign > 0 else (p_down, p_up)
    alpha = max(ALPHA, p_min)
    enough = n >= MIN_SEEDS
    direction = sign * d > 0
    if direction and enough and p_thesis <= alpha + 1e-12:
        verdict, rule, p = "holds", f"thesis' direction, p = {p_thesis:.2g} ≤ {alpha:.2g}", p_thesis
    elif direction:
        why = f"p = {p_thesis:.2g} > {alpha:.2g}" if enough else f"{_count(n, per)}, fewer than {MIN_SEEDS}"
        verdict, rule, p = "holds weakly", f"thesis' direction, {why}", p_thesis
    else:
        what = "no difference" if d == 0 else "the other direction"
        if enough and p_other <= alpha + 1e-12:
            verdict, rule, p = "contradicted", f"{what}, significant (p = {p_other:.2g})", p_other
        elif overlap and at_scale:
            verdict, rule, p = "not at this scale", f"{what} within the {per}' spread; {at_scale}", p_thesis
        else:
            reason = "outside the seeds' spread" if not overlap else "no evidence that scale would change it"
            verdict, rule, p = "contradicted", f"{what}, {reason}", p_thesis
    return Evidence(verdict, rule, f"{summary}; {spread}", seeds=seeds, spread=spread, p=float(p), n=n)


def similar(a, b, tolerance: float, *, names: tuple[str, str] = ("a", "b"), unit: str = "", fmt: str = ".3g",
            per: str = "seeds") -> Evidence:
    """Judge the claim "``a`` performs like ``b``" (within ``tolerance``, relative to ``b``'s median).

    With ``r = |median(a) - median(b)| / |median(b)|`` and the two one-sided permutation tests of
    :func:`compare` (independent seeds):

    * ``"holds"``: ``r <= tolerance``, neither direction significant, at least :data:`MIN_SEEDS`
      seeds on each side;
    * ``"holds weakly"``: ``r <= tolerance`` with fewer seeds;
    * ``"contradicted"``: either direction significant, or ``r > tolerance``.

    Args:
        a, b: per-seed numbers (NaN dropped and counted).
        tolerance: the largest relative difference still called similar (e.g. 0.1 for 10 %).
    """
    try:
        tol = float(tolerance)
    except (TypeError, ValueError):
        raise ValueError(f"tolerance must be a number; got {tolerance!r}") from None
    if not tol > 0:
        raise ValueError(f"tolerance must be positive (a relative difference, e.g. 0.1); got {tolerance!r}")
    if len(names) != 2:
        raise ValueError(f"names must be two labels (for a and b); got {names!r}")
    A, B = _values("a", a), _values("b", b)
    dropped = int(np.isnan(A).sum() + np.isnan(B).sum())
    A, B = A[~np.isnan(A)], B[~np.isnan(B)]
    if A.size == 0 or B.size == 0:
        raise ValueError(f"{'a' if A.size == 0 else 'b'} has no number that is not NaN: nothing to judge")
    ma, mb = float(np.median(A)), float(np.median(B))
    r = abs(ma - mb) / abs(mb) if mb != 0 else (0.0 if ma == 0 else math.inf)
    p_up, p_down, p_min = permutation_p_unpaired(A, B)
    n = int(min(A.size, B.size))
    alpha = max(ALPHA, p_min)
    enough = n >= MIN_SEEDS
    rng = lambda x: f"{_fmt(float(x.min()), fmt, unit)}–{_fmt(float(x.max()), fmt, unit)}"  # noqa: E731
    spread = f"ranges {rng(A)} vs {rng(B)}"
    seeds = f"{A.size} vs {_count(B.size, per)}" if A.size != B.size else f"{_count(A.size, per)} each"
    if dropped:
        seeds += f", {dropped} NaN dropped"
    p = min(p_up, p_down)
    significant = enough and p <= alpha + 1e-12
    within = r <= tol
    if significant:
        verdict, rule = "contradicted", f"one side significantly larger (p = {p:.2g} ≤ {alpha:.2g})"
    elif not within:
        verdict, rule = "contradicted", f"medians {r:.0%} apart, more than the {tol:.0%} tolerance"
    elif enough:
        verdict, rule = "holds", f"medians {r:.0%} apart (tolerance {tol:.0%}), no significant difference"
    else:
        verdict, rule = "holds weakly", f"medians {r:.0%} apart (tolerance {tol:.0%}), {_count(n, per)}, fewer than {MIN_SEEDS}"
    summary = f"{names[0]} {_fmt(ma, fmt, unit)} vs {names[1]} {_fmt(mb, fmt, unit)} (medians)"
    return Evidence(verdict, rule, f"{summary}; {spread}", seeds=seeds, spread=spread, p=float(p), n=n)
