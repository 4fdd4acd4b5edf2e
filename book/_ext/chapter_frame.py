"""Sphinx extension: what a chapter costs (at its top) and what held (at its end), from this build.

Two directives, each a placeholder filled at write time (``doctree-resolved``), when the chapter
has run:

* ``chapter-cost``: one sentence, how long this build ran the chapter's cells, read from the
  execution statistics myst-nb keeps (the same numbers as the execution statistics page), with
  whether they ran now or came from the cache;
* ``chapter-findings``: what the chapter found, first: the claims that held or were contradicted,
  each as a sentence with what was measured and at which budget (linked to its row), then how many
  the runs could not decide, from the same saved claims file;
* ``chapter-summary``: the verdicts of the chapter's claims as counts and one line per verdict
  naming the claims (each linked to its row), read from the ``claims_<chapter>.json`` the
  chapter's closing cell saved. Rows from precomputed results and self-checks are named apart,
  as on the reproduction page.

In a live notebook these directives show as plain text; the numbers they stand for are printed by
the chapter's own cells (its closing cell prints the run time, its claims table the tally).
"""

from __future__ import annotations

import html
import json
import re
import time
from datetime import datetime
from pathlib import Path

from docutils import nodes
from sphinx.util.docutils import SphinxDirective

VERDICTS = ("holds", "inconclusive", "undecidable", "not at this scale", "contradicted")
_TABLE_CALL = re.compile(r"ClaimsTable\(\s*[\"']([^\"']+)[\"']")


class chapter_cost(nodes.General, nodes.Element):
    pass


class chapter_summary(nodes.General, nodes.Element):
    pass


class chapter_findings(nodes.General, nodes.Element):
    pass


class _Placeholder(SphinxDirective):
    has_content = False
    node = None

    def run(self):
        return [self.node("")]


class ChapterCostDirective(_Placeholder):
    node = chapter_cost


class ChapterSummaryDirective(_Placeholder):
    node = chapter_summary


class ChapterFindingsDirective(_Placeholder):
    node = chapter_findings


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    return f"{seconds / 60:.1f} minutes"


def ran_now(exec_data: dict, build_started: float) -> bool:
    """Whether this build ran a page's cells (not a cache hit): myst-nb's cache mode records both as
    method "cache", with the time the cells ran, so a run of this build is one after ``build_started``."""
    return exec_data.get("method") != "cache" or float(exec_data.get("mtime") or 0) >= build_started


def cost_text(exec_data: dict | None, scale: str, build_started: float) -> str:
    """The sentence for ``chapter-cost`` from myst-nb's ``exec_data`` of the page (None: not executed);
    ``build_started``: when this build began (a time stamp), to tell a run of this build from a cache hit
    (myst-nb's cache mode records both as method "cache", with the time the cells ran)."""
    if not exec_data or exec_data.get("runtime") is None:
        return (f"This build did not execute this page's cells ({scale} scale), so it has no run time for "
                "them; see the execution statistics page.")
    when = datetime.fromtimestamp(exec_data["mtime"]).strftime("%Y-%m-%d %H:%M") if exec_data.get("mtime") else ""
    fresh = ran_now(exec_data, build_started)
    how = "ran them" if fresh else "took their outputs from its cache (their code has not changed since)"
    state = "" if exec_data.get("succeeded", True) else " and they failed"
    return (f"At {scale} scale its cells took {_duration(float(exec_data['runtime']))} when they last ran"
            f"{f' ({when})' if when else ''}; this build {how}{state}. The execution statistics page has every "
            "chapter's times.")


def summary_html(data: dict, link) -> str:
    """The closing summary of one chapter's claims (``data``: its saved claims file) as HTML;
    ``link(anchor)`` gives a row's URL."""
    rows = data["claims"]
    thesis = [r for r in rows if r.get("kind", "thesis") == "thesis" and not r.get("precomputed")]
    pre = [r for r in rows if r.get("kind", "thesis") == "thesis" and r.get("precomputed")]
    checks = [r for r in rows if r.get("kind", "thesis") == "self-check"]

    def named(items):
        return "; ".join(f'<a href="{html.escape(link(r["anchor"]))}">#{rows.index(r) + 1}</a> '
                         f'{html.escape(r["claim"])}' for r in items)

    def tally(items):
        counts = [(v, sum(r["verdict"] == v for r in items)) for v in VERDICTS]
        return ", ".join(f"{n} {v}" for v, n in counts if n) or "none"

    out = [f'<div class="chapter-summary"><p><strong>{len(thesis)} claim{"s" if len(thesis) != 1 else ""} '
           f'of the thesis judged by this build at {html.escape(data["scale"])} scale:</strong> {tally(thesis)}.</p>'
           '<ul>']
    for verdict in VERDICTS:
        items = [r for r in thesis if r["verdict"] == verdict]
        if items:
            out.append(f'<li><span class="verdict-badge verdict-{verdict.replace(" ", "-")}">{verdict}</span> '
                       f"{named(items)}</li>")
    out.append("</ul>")
    if pre:
        out.append(f"<p><strong>From precomputed runs</strong> (not rerun by this build; the same claims at a "
                   f"larger budget): {tally(pre)}. {named(pre)}.</p>")
    if checks:
        out.append(f"<p><strong>Self-checks of this project</strong> (not counted): {tally(checks)}.</p>")
    out.append("</div>")
    return "".join(out)


def findings_html(data: dict, link) -> str:
    """What a chapter found (``data``: its saved claims file), for the top of the chapter: each thesis
    claim that held or was contradicted as a sentence (claim, measured, budget, linked to its row), the
    build's rows before the precomputed ones, then how many rows the runs left undecided and why.
    ``link(anchor)`` gives a row's URL."""
    rows = data["claims"]
    thesis = [r for r in rows if r.get("kind", "thesis") == "thesis"]
    if not thesis:
        return '<div class="chapter-findings"><p>This chapter judged no claim of the thesis in this build.</p></div>'

    def sentence(r):
        where = "precomputed runs" if r.get("precomputed") else "this build"
        budget = f", at {html.escape(r['budget'])}" if r.get("budget") else ""
        return (f'<li><span class="verdict-badge verdict-{r["verdict"].replace(" ", "-")}">{r["verdict"]}</span> '
                f'<a href="{html.escape(link(r["anchor"]))}">#{rows.index(r) + 1}</a> {html.escape(r["claim"])}. '
                f'<span class="finding-measured">Measured ({where}{budget}): {html.escape(r["measured"])}</span></li>')

    decided = sorted((r for r in thesis if r["verdict"] in ("holds", "contradicted")),
                     key=lambda r: (bool(r.get("precomputed")), r["verdict"] != "contradicted"))
    rest = [r for r in thesis if r["verdict"] not in ("holds", "contradicted")]
    out = ['<div class="chapter-findings">']
    if decided:
        out.append(f"<p>Of the {len(thesis)} rows judging the thesis' claims ({data['scale']} scale build, "
                   f"precomputed rows included), {len(decided)} reach a verdict:</p><ul>"
                   + "".join(sentence(r) for r in decided) + "</ul>")
    else:
        out.append(f"<p>None of the {len(thesis)} rows judging the thesis' claims ({data['scale']} scale build, "
                   "precomputed rows included) reaches a verdict either way.</p>")
    if rest:
        counts = [(v, sum(r["verdict"] == v for r in rest)) for v in VERDICTS if v not in ("holds", "contradicted")]
        why = {"inconclusive": "the runs lean one way or none, without significance",
               "undecidable": "too few seeds for any test to reach p ≤ 0.05",
               "not at this scale": "the thesis words them at a budget this run does not reach"}
        out.append("<p>Undecided: " + "; ".join(f"{n} {v} ({why[v]})" for v, n in counts if n)
                   + ". The claims table at the end has every row.</p>")
    out.append("</div>")
    return "".join(out)


def _chapter_of(app, docname: str) -> str | None:
    path = Path(app.env.doc2path(docname))
    if not path.exists():
        return None
    found = _TABLE_CALL.findall(path.read_text(encoding="utf-8"))
    return found[0] if found else None


def _fill(app, doctree, docname):
    costs = list(doctree.findall(chapter_cost))
    summaries = list(doctree.findall(chapter_summary))
    findings = list(doctree.findall(chapter_findings))
    if not costs and not summaries and not findings:
        return
    from myst_nb.sphinx_ import NbMetadataCollector

    from thesislib import scale as _scale
    from thesislib.paths import results_dir

    exec_data = NbMetadataCollector.get_exec_data(app.env, docname)
    started = getattr(app, "_chapter_frame_started", 0.0)
    for node in costs:
        node.replace_self(nodes.paragraph(text=cost_text(exec_data, _scale.current(), started),
                                          classes=["chapter-cost"]))
    chapter = _chapter_of(app, docname)
    path = results_dir() / f"claims_{chapter}.json" if chapter else None
    for node, render in [(n, summary_html) for n in summaries] + [(n, findings_html) for n in findings]:
        if path is None or not path.exists():
            node.replace_self(nodes.paragraph(text="This chapter saved no claims in this build."))
            continue
        data = json.loads(path.read_text(encoding="utf-8"))
        node.replace_self(nodes.raw("", render(data, lambda anchor: f"#{anchor}"), format="html"))


def _started(app):
    app._chapter_frame_started = time.time()


def setup(app):
    app.connect("builder-inited", _started)
    app.add_node(chapter_cost)
    app.add_node(chapter_summary)
    app.add_node(chapter_findings)
    app.add_directive("chapter-findings", ChapterFindingsDirective)
    app.add_directive("chapter-cost", ChapterCostDirective)
    app.add_directive("chapter-summary", ChapterSummaryDirective)
    app.connect("doctree-resolved", _fill)
    return {"version": "0.1", "parallel_read_safe": True, "parallel_write_safe": True}
