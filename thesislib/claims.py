"""The closing table of every chapter: thesis claim, thesis number, measured number, verdict.

Each row is computed in the notebook from the run that produced the chapter's
figures; nothing is typed in by hand. A verdict is one of :data:`VERDICTS`::

    table = ClaimsTable("ch2")
    table.add("RQ with alpha = 500 equals SE", thesis="Fig. 2.5 (visually identical)",
              measured=f"max |K_RQ - K_SE| = {gap:.1e}", verdict=judge(gap < 1e-3))
    table            # renders as an HTML table in the notebook and the book
    table.save()     # JSON in thesislib.paths.results_dir(), for the summary page
"""

from __future__ import annotations

import html
import json
import os
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

__all__ = ["VERDICTS", "Claim", "ClaimsTable", "judge"]

VERDICTS = ("holds", "holds weakly", "not at this scale", "contradicted")


def judge(holds: bool, weakly: bool = False, scale_limited: bool = False) -> str:
    """A verdict from tests computed in the notebook, checked in this order.

    Args:
        holds: the measured number supports the claim fully -> ``"holds"``.
        weakly: otherwise, it supports it in part (right direction, smaller
            size) -> ``"holds weakly"``.
        scale_limited: otherwise, the run is too small to tell ->
            ``"not at this scale"``; if none applies -> ``"contradicted"``.
    """
    if holds:
        return "holds"
    if weakly:
        return "holds weakly"
    return "not at this scale" if scale_limited else "contradicted"


@dataclass(frozen=True)
class Claim:
    """One row: what the thesis says, its number, what the notebook measured, the verdict."""

    claim: str
    thesis: str
    measured: str
    verdict: str

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict must be one of {', '.join(VERDICTS)}; got {self.verdict!r}")


class ClaimsTable:
    """The claims of one chapter, rendered as a table and saved as JSON."""

    def __init__(self, chapter: str, scale: str | None = None):
        from . import scale as _scale

        self.chapter = str(chapter)
        self.scale = _scale.current() if scale is None else _scale.validate(scale)
        self.claims: list[Claim] = []

    def add(self, claim: str, thesis: str, measured: str, verdict: str) -> Claim:
        row = Claim(str(claim), str(thesis), str(measured), verdict)
        self.claims.append(row)
        return row

    def to_dict(self) -> dict:
        return {"chapter": self.chapter, "scale": self.scale, "claims": [asdict(c) for c in self.claims]}

    def to_markdown(self) -> str:
        lines = ["| claim | thesis | measured | verdict |", "|---|---|---|---|"]
        for c in self.claims:
            cells = (c.claim, c.thesis, c.measured, c.verdict)
            lines.append("| " + " | ".join(x.replace("|", "\\|") for x in cells) + " |")
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        head = "".join(f"<th>{h}</th>" for h in ("Thesis claim", "Thesis", f"Measured ({self.scale} scale)", "Verdict"))
        rows = []
        for c in self.claims:
            cells = "".join(f"<td>{html.escape(x)}</td>" for x in (c.claim, c.thesis, c.measured))
            rows.append(f'<tr>{cells}<td class="verdict verdict-{c.verdict.replace(" ", "-")}">{c.verdict}</td></tr>')
        return (
            f'<table class="claims-table"><thead><tr>{head}</tr></thead>'
            f"<tbody>{''.join(rows)}</tbody></table>"
        )

    def save(self, folder: str | os.PathLike | None = None) -> Path:
        """Write ``claims_<chapter>.json`` atomically (temp file + rename); returns its path."""
        from .paths import results_dir

        target_dir = Path(folder) if folder is not None else results_dir(self.scale)
        target_dir.mkdir(parents=True, exist_ok=True)
        target = target_dir / f"claims_{self.chapter}.json"
        fd, tmp = tempfile.mkstemp(dir=target_dir, prefix=".claims-", suffix=".json")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(self.to_dict(), fh, indent=2)
        os.replace(tmp, target)
        return target

    @classmethod
    def load(cls, path: str | os.PathLike) -> "ClaimsTable":
        data = json.loads(Path(path).read_text(encoding="utf-8"))
        table = cls(data["chapter"], data["scale"])
        for row in data["claims"]:
            table.add(**row)
        return table
