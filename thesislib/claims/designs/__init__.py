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

from . import ch2, ch3, ch4, ch5, tutorial
from .base import SCALES, TESTS, Design

__all__ = ["Design", "TESTS", "DESIGNS", "get", "check", "rows"]


def _collect() -> dict:
    out = {}
    for module in (ch2, ch3, ch4, ch5, tutorial):
        for d in module.DESIGNS:
            if d.key in out:
                raise ValueError(f"design {d.key} is declared twice")
            out[d.key] = d
    return out


#: every declared design by key
DESIGNS: dict = _collect()


def get(key: str) -> Design:
    """The design ``key`` (``"ch5.A1"``); a clear error for an undeclared one."""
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


def rows(scales=SCALES) -> list[dict]:
    """The registry as rows (for the reproduction page): key, claim, source, test, rivals, margin,
    at convergence, and per scale the seeds and the smallest p of each variant."""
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
                                " / ".join(f"{s} {', '.join(x)}" for s, x in r.items()))
                                for v, r in rivals.items() if r)
        out.append({"key": d.key, "claim": d.claim, "source": d.source,
                    "test": "; ".join((f"{v}: " if v else "") + t for v, t in tests.items()), "expect": d.expect,
                    "rivals": rivals_text, "margin": "" if d.margin is None else f"{d.margin:g} ({d.margin_source})",
                    "at_convergence": d.at_convergence, "p_min": per, "note": d.note})
    return out
