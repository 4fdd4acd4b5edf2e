"""Sphinx extension: what a chapter costs (at its top) and what held (at its end), from this build.

Two directives, each a placeholder filled at write time (``doctree-resolved``), when the chapter
has run:

* ``chapter-cost``: one sentence, how long this build ran the chapter's cells, read from the
  execution statistics myst-nb keeps (the same numbers as the execution statistics page), with
  whether they ran now or came from the cache;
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


class _Placeholder(SphinxDirective):
    has_content = False
    node = None

    def run(self):
        return [self.node("")]


class ChapterCostDirective(_Placeholder):
    node = chapter_cost


class ChapterSummaryDirective(_Placeholder):
    node = chapter_summary


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    return f"{seconds / 60:.1f} minutes"


def cost_text(exec_data: dict | None, scale: str, build_started: float) -> str:
    """The sentence for ``chapter-cost`` from myst-nb's ``exec_data`` of the page (None: not executed);
    ``build_started``: when this build began (a time stamp), to tell a run of this build from a cache hit
    (myst-nb's cache mode records both as method "cache", with the time the cells ran)."""
    if not exec_data or exec_data.get("runtime") is None:
        return (f"This build did not execute this page's cells ({scale} scale), so it has no run time for "
                "them; see the execution statistics page.")
    when = datetime.fromtimestamp(exec_data["mtime"]).strftime("%Y-%m-%d %H:%M") if exec_data.get("mtime") else ""
    fresh = exec_data.get("method") != "cache" or float(exec_data.get("mtime") or 0) >= build_started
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


def _chapter_of(app, docname: str) -> str | None:
    path = Path(app.env.doc2path(docname))
    if not path.exists():
        return None
    found = _TABLE_CALL.findall(path.read_text(encoding="utf-8"))
    return found[0] if found else None


def _fill(app, doctree, docname):
    costs = list(doctree.findall(chapter_cost))
    summaries = list(doctree.findall(chapter_summary))
    if not costs and not summaries:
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
    for node in summaries:
        if path is None or not path.exists():
            node.replace_self(nodes.paragraph(text="This chapter saved no claims in this build."))
            continue
        data = json.loads(path.read_text(encoding="utf-8"))
        node.replace_self(nodes.raw("", summary_html(data, lambda anchor: f"#{anchor}"), format="html"))


def _started(app):
    app._chapter_frame_started = time.time()


def setup(app):
    app.connect("builder-inited", _started)
    app.add_node(chapter_cost)
    app.add_node(chapter_summary)
    app.add_directive("chapter-cost", ChapterCostDirective)
    app.add_directive("chapter-summary", ChapterSummaryDirective)
    app.connect("doctree-resolved", _fill)
    return {"version": "0.1", "parallel_read_safe": True, "parallel_write_safe": True}
