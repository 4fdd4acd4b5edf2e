"""A claims row's design (:class:`Design`) and the tests it can declare; the registry is the package
(:mod:`thesislib.claims.designs`)."""

from __future__ import annotations

from dataclasses import dataclass, field

from ..statistics import inverse_binomial
from ..verdicts import ALPHA

__all__ = ["Design", "TESTS", "SCALES"]

#: the tests a design can declare: an exact (deterministic) check; per-seed numbers unpaired, paired by
#: seed, or against a constant; an equivalence test (TOST) unpaired or against a constant; a number the
#: thesis reached at a budget this run does not reach (never decided)
TESTS = ("exact", "unpaired", "paired", "constant", "equivalence", "equivalence-constant", "budget")
SCALES = ("smoke", "book", "full")


@dataclass(frozen=True)
class Design:
    """The design of one claims row (or of one kind of row over several tasks or result files).

    Attributes:
        key: ``"<chapter>.<name>"``, what ``ClaimsTable.add(design=...)`` names.
        claim: what the thesis claims, in its words (the row's text may add the task).
        source: where the thesis says it (section, figure, table).
        test: one of :data:`TESTS`, or ``{variant: test}`` where the variants differ (runs paired by
            seed in one source, unpaired in another).
        expect: the direction the thesis states (``">"``, ``"<"``), fixed here, never by the data;
            ``""`` for exact checks, equivalences and budget rows.
        rivals: the other sides of a claim made of several comparisons ("beats each of ..."), joined
            by :func:`thesislib.claims.all_of` (Holm's adjustment over them); empty for one comparison;
            ``{variant: rivals}`` or ``{variant: {scale: rivals}}`` where they differ (the methods a
            comparison runs at that scale).
        units: seeds (or pairs, collections, ...) per side, by variant: ``{variant: n}``, ``n`` an int,
            a pair ``(n, m)`` for unpaired sides of different sizes, or ``{scale: n}``; the variant
            ``""`` is the default. A string (``"parents"``) declares units the data size (the elites
            of a collection): their number is not fixed in advance, only what they are. ``None`` for a
            test without seeds (exact, budget).
        margin: the tolerance of an equivalence or the margin of a comparison (relative, e.g. 0.1).
        margin_source: where the margin comes from (the thesis' words, or the book's choice and why).
        at_convergence: the thesis words the claim at its budget (at convergence): *not at this scale*
            below it.
        note: why the design is as it is (what it replaced, what the thesis did).
    """

    key: str
    claim: str
    source: str
    test: str | dict
    expect: str = ""
    rivals: tuple | dict = ()
    units: dict | None = None
    margin: float | None = None
    margin_source: str = ""
    at_convergence: bool = False
    note: str = ""
    variants: tuple = field(default=(), init=False, repr=False)

    def __post_init__(self):
        tests = set(self.test.values()) if isinstance(self.test, dict) else {self.test}
        bad = tests - set(TESTS)
        if bad:
            raise ValueError(f"{self.key}: test must be one of {', '.join(TESTS)}; got {sorted(bad)}")
        if self.expect not in ("", ">", "<"):
            raise ValueError(f"{self.key}: expect must be '>', '<' or ''; got {self.expect!r}")
        if tests <= {"exact", "budget"} and self.units is not None:
            raise ValueError(f"{self.key}: a {self.test} row has no seeds; units must be None")
        if not tests <= {"exact", "budget"} and not self.units:
            raise ValueError(f"{self.key}: a {self.test} row needs units (seeds per side, by variant)")
        if any(t.startswith("equivalence") for t in tests) and self.margin is None:
            raise ValueError(f"{self.key}: an equivalence needs a margin (and margin_source)")
        if self.margin is not None and not self.margin_source:
            raise ValueError(f"{self.key}: say where the margin {self.margin:g} comes from (margin_source)")
        object.__setattr__(self, "variants", tuple(self.units or ()))

    def test_of(self, variant: str = "") -> str:
        """The test of ``variant``."""
        if not isinstance(self.test, dict):
            return self.test
        if variant not in self.test:
            raise ValueError(f"design {self.key}: no test declared for variant {variant!r}; declared: "
                             f"{', '.join(map(repr, self.test))}")
        return self.test[variant]

    def rivals_of(self, scale: str, variant: str = "") -> tuple:
        """The rivals of ``variant`` at ``scale`` (empty: one comparison)."""
        r = self.rivals
        if isinstance(r, dict):
            if variant not in r:
                raise ValueError(f"design {self.key}: no rivals declared for variant {variant!r}; declared: "
                                 f"{', '.join(map(repr, r))}")
            r = r[variant]
            if isinstance(r, dict):
                r = r[scale]
        return tuple(r)

    def parts(self, scale: str, variant: str = "") -> int:
        """How many comparisons the row joins (1, or one per rival)."""
        return max(1, len(self.rivals_of(scale, variant)))

    def n(self, scale: str, variant: str = ""):
        """Seeds per side at ``scale`` for ``variant`` (an int, or ``(n, m)``); None without seeds."""
        if self.units is None:
            return None
        if variant not in self.units:
            known = ", ".join(repr(v) for v in self.units)
            raise ValueError(f"design {self.key}: variant {variant!r} is not declared; declared: {known}")
        n = self.units[variant]
        if isinstance(n, dict):
            if scale not in n:
                raise ValueError(f"design {self.key}[{variant!r}]: no seeds declared for scale {scale!r}; "
                                 f"declared: {', '.join(n)}")
            n = n[scale]
        return n

    def p_min(self, scale: str, variant: str = "") -> float | None:
        """The smallest p one comparison of this design can reach at ``scale`` (0 for an exact check,
        None at a budget): ``1/C(n+m, n)`` unpaired, ``1/2^n`` paired or against a constant."""
        test = self.test_of(variant)
        if test == "exact":
            return 0.0
        if test == "budget":
            return None
        n = self.n(scale, variant)
        if isinstance(n, str):  # as many as the data has
            return None
        if test in ("unpaired", "equivalence"):
            a, b = n if isinstance(n, (tuple, list)) else (n, n)
            return inverse_binomial(int(a) + int(b), int(a))
        return 0.5 ** int(n)

    def decidable(self, scale: str, variant: str = "") -> bool:
        """Whether some data could make the row hold (every comparison reaching ALPHA)."""
        p = self.p_min(scale, variant)
        return p is not None and p <= ALPHA + 1e-12
