"""A chapter's closing table: one row per claim, rendered in the notebook and the book, saved as JSON.

``table.add(claim, thesis, evidence, design="ch5.A1")`` appends a row whose verdict comes from
:mod:`thesislib.claims.verdicts` and whose design (test, rivals, margin, seeds per scale) was declared
before the data in :mod:`thesislib.claims.designs` (checked here); ``self_check=True`` marks a row that checks
this project rather than a claim of the thesis (matched step sizes, a time
budget): such rows are shown apart and left out of the chapter's tallies; the table renders as HTML (``_repr_html_``)
and as Markdown, and :meth:`ClaimsTable.save` writes ``claims_<chapter>.json`` through
the library's atomic writer (:func:`thesislib.files.atomic_write_text`), with the
numeric settings that decided its numbers (:func:`thesislib.dispatch.provenance`).
"""

from __future__ import annotations

import html
import json
import os
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from .. import dispatch
from .. import scale as _scale
from ..files import atomic_write_text
from ..paths import results_dir
from . import designs as _designs
from .verdicts import VERDICTS, Evidence

__all__ = ["Claim", "ClaimsTable", "Excerpt", "KINDS"]

KINDS = ("thesis", "self-check")


@dataclass(frozen=True)
class Claim:
    """One row: the claim, the thesis' number, what the notebook measured, the verdict and what it rests on."""

    claim: str
    thesis: str
    measured: str
    verdict: str
    rule: str = ""
    seeds: str = "exact"
    spread: str = ""
    p: float | None = None
    anchor: str = ""
    kind: str = "thesis"  # "thesis": a claim of the thesis; "self-check": a check of this project (not tallied)
    budget: str = ""  # the run's budget against the thesis' ("20,500 of 1e+06 evaluations per run"); "" if none
    fraction: float | None = None  # the run's budget as a fraction of the thesis'
    precomputed: bool = False  # from a committed results file, not computed by this build
    design: str = ""  # the key of its declared design (thesislib.claims.designs), with its variant: "ch5.A1[kicker]"
    p_min: float | None = None  # the smallest p its design can reach at this scale (0: exact; None: a budget row)

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict must be one of {', '.join(VERDICTS)}; got {self.verdict!r}")
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {', '.join(KINDS)}; got {self.kind!r}")


def _budget(budget) -> tuple[str, float] | None:
    """``(text, fraction)`` for ``(run, thesis, what)``; None for None."""
    if budget is None:
        return None
    try:
        run, thesis, what = budget
        run, thesis = float(run), float(thesis)
    except (TypeError, ValueError):
        raise ValueError(f"budget must be (run, thesis, what), two positive numbers and a unit; "
                         f"got {budget!r}") from None
    if not (run > 0 and thesis > 0):
        raise ValueError(f"budget must be (run, thesis, what) with positive numbers; got {budget!r}")
    return f"{run:,.0f} of {thesis:,.0f} {what}", run / thesis


def _slug(text: str) -> str:
    return "".join(ch if ch.isalnum() else "-" for ch in text.lower()).strip("-")


def _badge(c: Claim) -> str:
    return f'<span class="verdict-badge verdict-{c.verdict.replace(" ", "-")}">{c.verdict}</span>'


@dataclass(frozen=True)
class Excerpt:
    """Rows of a chapter's table shown inside a section (:meth:`ClaimsTable.excerpt`): ``rows`` are
    ``(number in the table, Claim)`` pairs; rendered as HTML (the table's columns, class ``claims-excerpt``,
    each number a link to the row, no anchor of its own) and as plain text."""

    rows: tuple
    caption: str

    def _repr_html_(self) -> str:
        head = "".join(f"<th>{h}</th>" for h in ("#", "Thesis claim", "Thesis", "Measured", "Seeds", "Verdict"))
        body = "".join(
            f'<tr><td><a href="#{html.escape(c.anchor)}">{i}</a></td>'
            + "".join(f"<td>{html.escape(x)}</td>" for x in (c.claim, c.thesis, c.measured, c.seeds))
            + f'<td class="verdict verdict-{c.verdict.replace(" ", "-")}">{_badge(c)}<br><small>'
            f"{html.escape(c.rule)}</small></td></tr>" for i, c in self.rows)
        return (f'<div class="claims-wrap"><table class="claims-table claims-excerpt"><caption>'
                f"{html.escape(self.caption)}</caption><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>")

    def __repr__(self) -> str:
        return "\n".join([self.caption] + [f"#{i} {c.verdict}: {c.claim}" for i, c in self.rows])


class ClaimsTable:
    """The claims of one chapter, rendered as a table and saved as JSON."""

    def __init__(self, chapter: str, scale: str | None = None, budget: tuple | None = None):
        """``budget``: ``(run, thesis, what)``, the budget of this chapter's runs against the thesis' (rows
        may give their own); ``None`` where the chapter's checks have no budget (exact computations)."""
        self.chapter = str(chapter)
        self.scale = _scale.current() if scale is None else _scale.validate(scale)
        self.budget = _budget(budget)
        self.claims: list[Claim] = []

    def add(self, claim: str, thesis: str, evidence: Evidence, measured: str = "", self_check: bool = False,
            budget: tuple | None | str = "table", precomputed: bool = False, *,
            design: "str | _designs.Design | None" = None, variant: str = "") -> Claim:
        """Append one row; ``measured`` (optional) adds context to the evidence's summary; ``self_check``
        marks a check of this project, not a thesis claim (shown apart, not tallied); ``budget``
        ``(run, thesis, what)`` is the row's own, ``None`` none, and by default the table's (none for an
        exact check: a computation, not a search); ``precomputed`` marks a row computed from a committed
        results file rather than by this build.

        ``design`` (required) is the key of the row's declared design in :mod:`thesislib.claims.designs`
        (or a :class:`~thesislib.claims.designs.Design` declared in a reader's own notebook before its
        runs), ``variant`` the task or results file it is declared for. The row is checked against it
        (:func:`thesislib.claims.designs.check`: the test, the rivals, the seeds at this scale), and a
        claim the design marks *at convergence* is *not at this scale* when the row's budget is below
        the thesis'."""
        if not isinstance(evidence, Evidence):
            raise ValueError("evidence must come from claims.compare(...) or claims.exact(...); "
                             f"got {type(evidence).__name__}")
        if design is None:
            raise ValueError(f"row {claim!r}: design is required (the key of its declared design in "
                             "thesislib/claims/designs, or a claims.designs.Design)")
        plan = design if isinstance(design, _designs.Design) else _designs.get(str(design))
        _designs.check(plan, str(variant), self.scale, evidence)
        text = "; ".join(x for x in (evidence.summary, str(measured)) if x)
        if isinstance(budget, str):
            if budget != "table":
                raise ValueError(f"budget must be (run, thesis, what), None or 'table'; got {budget!r}")
            spent = None if evidence.seeds == "exact" else self.budget
        else:
            spent = _budget(budget)
        verdict, rule = evidence.verdict, evidence.rule
        if plan.at_convergence and spent and spent[1] < 1 and verdict != "not at this scale":
            rule = (f"a claim at convergence (the thesis' budget); this run had {spent[1]:.1%} of it; here: "
                    f"{verdict}, {rule}")
            verdict = "not at this scale"
        row = Claim(str(claim), str(thesis), text, verdict, rule, evidence.seeds,
                    evidence.spread, evidence.p, f"claim-{_slug(self.chapter.split('_', 1)[0])}-{len(self.claims) + 1}",
                    "self-check" if self_check else "thesis", *(spent or ("", None)), bool(precomputed),
                    plan.key + (f"[{variant}]" if variant else ""), evidence.p_min)
        self.claims.append(row)
        return row

    def use_budget(self, budget: tuple | None) -> None:
        """The budget ``(run, thesis, what)`` of the rows added from now on (``None``: none), e.g. before
        the rows of another study."""
        self.budget = _budget(budget)

    @property
    def thesis_claims(self) -> list[Claim]:
        """The rows that judge a claim of the thesis (the ones the tallies count)."""
        return [c for c in self.claims if c.kind == "thesis"]

    @property
    def self_checks(self) -> list[Claim]:
        return [c for c in self.claims if c.kind == "self-check"]

    def to_dict(self) -> dict:
        """The table and, under ``machine``, what decided its numbers (:func:`thesislib.dispatch.provenance`)."""
        return {"chapter": self.chapter, "scale": self.scale, "claims": [asdict(c) for c in self.claims],
                "machine": dispatch.provenance()}

    def to_markdown(self) -> str:
        lines = []
        for title, rows in (("", self.thesis_claims), ("Self-checks of this project (not counted)", self.self_checks)):
            if not rows:
                continue
            if title:
                lines += ["", f"**{title}**", ""]
            lines += ["| claim | thesis | measured | seeds | verdict |", "|---|---|---|---|---|"]
            for c in rows:
                cells = (c.claim, c.thesis, c.measured, c.seeds, c.verdict)
                lines.append("| " + " | ".join(x.replace("|", "\\|") for x in cells) + " |")
        return "\n".join(lines)

    def _rows_html(self, rows) -> str:
        out = []
        for c in rows:
            i = self.claims.index(c) + 1
            cells = "".join(f"<td>{html.escape(x)}</td>" for x in (c.claim, c.thesis, c.measured, c.seeds))
            badge = f"{_badge(c)}<br><small>{html.escape(c.rule)}</small>"
            if c.design:
                floor = ("" if c.p_min is None else "; exact" if c.p_min == 0 else
                         f"; smallest reachable p {c.p_min:.2g}")
                badge += f'<br><small class="claim-design">design {html.escape(c.design)}{floor}</small>'
            out.append(f'<tr id="{c.anchor}"><td>{i}</td>{cells}'
                       f'<td class="verdict verdict-{c.verdict.replace(" ", "-")}">{badge}</td></tr>')
        return "".join(out)

    def excerpt(self, rows, caption: str) -> "Excerpt":
        """Some of this table's ``rows`` (:class:`Claim` objects it holds, e.g. ``table.claims[n:]`` after a
        section added them) shown where a section judges them: each row's number links to its row in the
        chapter's table, beside its claim, its measured numbers and its verdict; ``caption`` says what they are
        judged on. The rows stay in the table (and its tallies) once: the excerpt repeats no anchor."""
        rows = list(rows)
        foreign = [c.claim for c in rows if not any(c is held for held in self.claims)]
        if foreign:
            raise ValueError(f"rows must be rows of this table (from its .claims); {foreign[0]!r} is not")
        if not str(caption).strip():
            raise ValueError("caption is empty: say what the rows are judged on")
        return Excerpt(tuple((self.claims.index(c) + 1, c) for c in rows), str(caption))

    def _repr_html_(self) -> str:
        head = "".join(f"<th>{h}</th>" for h in ("#", "Thesis claim", "Thesis", f"Measured ({self.scale} scale)",
                                                 "Seeds", "Verdict"))
        def tally(rows):  # as the chapter's closing summary and the reproduction page count them
            counts = {v: sum(c.verdict == v for c in rows) for v in VERDICTS}
            return ", ".join(f"{n} {v}" for v, n in counts.items() if n) or "none"

        built = [c for c in self.thesis_claims if not c.precomputed]
        pre = [c for c in self.thesis_claims if c.precomputed]
        counted = (f"{len(built)} judged by this build: {tally(built)}"
                   + (f"; {len(pre)} from precomputed runs, not rerun by this build: {tally(pre)}" if pre else ""))
        caption = (f"The thesis' claims checked by this chapter at {self.scale} scale, with the verdicts of the "
                   f"rules on the reproduction page ({counted if self.thesis_claims else 'none yet'})")
        body = (f'<table class="claims-table"><caption>{html.escape(caption)}</caption><thead><tr>{head}</tr></thead>'
                f"<tbody>{self._rows_html(self.thesis_claims)}</tbody></table>")
        if self.self_checks:
            check_head = head.replace("Thesis claim", "Self-check of this project")
            body += ('<table class="claims-table claims-table-self-checks"><caption>Self-checks of this project: '
                     "not claims of the thesis, not counted in the tallies</caption><thead>"
                     f"<tr>{check_head}</tr></thead><tbody>{self._rows_html(self.self_checks)}</tbody></table>")
        return f'<div class="claims-wrap">{body}</div>'

    def save(self, folder: str | os.PathLike | None = None) -> Path:
        """Write ``claims_<chapter>.json`` into ``folder`` (default: :func:`thesislib.paths.results_dir`)
        with the library's atomic writer (flushed, renamed into place, no temporary file left behind
        on failure); returns its path."""
        target_dir = Path(folder) if folder is not None else results_dir(self.scale)
        target_dir.mkdir(parents=True, exist_ok=True)
        return atomic_write_text(target_dir / f"claims_{self.chapter}.json", json.dumps(self.to_dict(), indent=2))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "ClaimsTable":
        data = json.loads(Path(path).read_text(encoding="utf-8"))
        table = cls(data["chapter"], data["scale"])
        known = {f.name for f in fields(Claim)}
        for row in data["claims"]:
            table.claims.append(Claim(**{k: v for k, v in row.items() if k in known}))
        return table
