"""Each claims row's design, declared before the data it judges: the test, the rivals, the margin and
where it comes from, whether the thesis words it at convergence, and how many seeds (or pairs) each
scale runs, hence the smallest p the design can reach.

One module per chapter holds its designs (:mod:`.ch2` ... :mod:`.tutorial`); ``git log`` on them shows
that a design was committed before the runs it judges. :meth:`thesislib.claims.ClaimsTable.add` takes
``design="<key>"`` (and ``variant=`` where one design judges several tasks or result files) and
checks the row against it:

* the row's test is the declared one (an exact check, a comparison paired or not, an equivalence,
  a number at a budget), joined over the declared number of rivals;
* its seeds are the declared ones at this scale, i.e. its smallest reachable p is the design's
  (fewer only where NaN seeds were dropped, which the row says);
* a claim the thesis words "at convergence" is *not at this scale* below the thesis' budget, whatever
  the run leans to (one rule for every such claim).

A row without a declared design is an error, so every row of every chapter has one. A design whose
smallest p exceeds 0.05 is *undecidable* at that scale: no data could make it hold or contradict it::

    >>> from thesislib.claims import designs
    >>> d = designs.get("ch5.A1")
    >>> d.p_min("book", "kicker-5x")          # 5 seeds paired: 1/32
    0.03125
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..statistics import inverse_binomial
from ..verdicts import ALPHA

__all__ = ["Design", "TESTS", "DESIGNS", "get", "check", "rows"]

#: the tests a design can declare: an exact (deterministic) check; per-seed numbers unpaired, paired by
#: seed, or against a constant; an equivalence test (TOST) unpaired or against a constant; a number the
#: thesis reached at a budget this run does not reach (never decided)
TESTS = ("exact", "unpaired", "paired", "constant", "equivalence", "equivalence-constant", "budget")
_SCALES = ("smoke", "book", "full")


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


def _collect() -> dict:
    from . import ch2, ch3, ch4, ch5, tutorial

    out = {}
    for module in (ch2, ch3, ch4, ch5, tutorial):
        for d in module.DESIGNS:
            if d.key in out:
                raise ValueError(f"design {d.key} is declared twice")
            out[d.key] = d
    return out


DESIGNS: dict = {}


def get(key: str) -> Design:
    """The design ``key`` (``"ch5.A1"``); a clear error for an undeclared one."""
    if not DESIGNS:
        DESIGNS.update(_collect())
    if key not in DESIGNS:
        chapter = key.split(".", 1)[0]
        near = [k for k in DESIGNS if k.startswith(chapter + ".")]
        raise ValueError(f"design={key!r} is not declared in thesislib/claims/designs (declare the row's test, "
                         f"rivals, margin and seeds there before running it); {chapter}'s designs: "
                         f"{', '.join(near) or 'none'}")
    return DESIGNS[key]


def check(design: Design, variant: str, scale: str, evidence) -> None:
    """Raise ValueError if ``evidence`` was not made by ``design`` at ``scale`` (another test, other
    seeds, another number of rivals): the row must be judged as declared."""
    where = f"design {design.key}" + (f"[{variant!r}]" if variant else "")
    test = design.test_of(variant)
    exact_row, budget_row = evidence.seeds == "exact", evidence.seeds == "budget"
    if (test == "exact") != exact_row:
        raise ValueError(f"{where} declares test={test!r}, but the row is "
                         f"{'an exact check' if exact_row else 'not an exact check'}")
    if (test == "budget") != budget_row:
        raise ValueError(f"{where} declares test={test!r}, but the row is "
                         f"{'a number at a budget' if budget_row else 'not a number at a budget'}")
    if test in ("exact", "budget"):
        return
    parts, declared_parts = getattr(evidence, "parts", 1), design.parts(scale, variant)
    if parts != declared_parts:
        rivals = ", ".join(design.rivals_of(scale, variant)) or "one"
        raise ValueError(f"{where} declares {declared_parts} comparison(s) at {scale} scale ({rivals}); "
                         f"the row joins {parts}")
    declared, got = design.p_min(scale, variant), evidence.p_min
    if got is None:
        raise ValueError(f"{where}: the row's evidence has no smallest p (made by an old version?)")
    if declared is None:  # units sized by the data (e.g. every parent of a collection)
        return
    dropped = "NaN dropped" in (evidence.seeds or "")
    if abs(got - declared) > 1e-12 * max(1.0, declared) and not (dropped and got > declared):
        raise ValueError(f"{where} declares {design.n(scale, variant)} per side at {scale} scale (smallest p "
                         f"{declared:.2g}); the row has {evidence.seeds} (smallest p {got:.2g}): change the design "
                         "first, in its own commit, if the seeds are meant to change")


def rows(scales=_SCALES) -> list[dict]:
    """The registry as rows (for the reproduction page): key, claim, source, test, rivals, margin,
    at convergence, and per scale the seeds and the smallest p of each variant."""
    if not DESIGNS:
        DESIGNS.update(_collect())
    out = []
    for d in DESIGNS.values():
        per = {}
        for s in scales:
            cells = []
            for v in (d.variants or ("",)):
                try:
                    p = d.p_min(s, v)
                except ValueError:
                    continue
                label = f"{v}: " if v else ""
                n = d.n(s, v) if d.units else None
                shown = (f"per {n}" if isinstance(n, str) else "—" if p is None else "exact" if p == 0
                         else f"{p:.2g}")
                cells.append(f"{label}{shown}")
            per[s] = "; ".join(cells)
        tests = d.test if isinstance(d.test, dict) else {"": d.test}
        rivals = d.rivals if isinstance(d.rivals, dict) else {"": d.rivals}
        rivals_text = "; ".join((f"{v}: " if v else "") + (", ".join(r) if not isinstance(r, dict) else
                                " / ".join(f"{s} {', '.join(x)}" for s, x in r.items())) for v, r in rivals.items() if r)
        out.append({"key": d.key, "claim": d.claim, "source": d.source,
                    "test": "; ".join((f"{v}: " if v else "") + t for v, t in tests.items()), "expect": d.expect,
                    "rivals": rivals_text, "margin": "" if d.margin is None else f"{d.margin:g} ({d.margin_source})",
                    "at_convergence": d.at_convergence, "p_min": per, "note": d.note})
    return out
