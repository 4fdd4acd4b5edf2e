"""Sphinx extension: the ``claims-summary`` directive gathers every chapter's claims.

Each chapter notebook saves its closing table as ``claims_<chapter>.json`` in
``thesislib.paths.results_dir()`` while it runs. The directive leaves a
placeholder; at write time (``doctree-resolved``), after every notebook of the
build has run, it is replaced by

* a matrix chapter x verdict (how many thesis claims of each chapter got each
  verdict; a chapter's self-checks of this project are counted apart),
* one line per claim: a coloured verdict badge, the claim, its scale and seeds,
  linked to the claim's row in its chapter (the rows carry ``id="claim-chN-K"``).

A chapter's page is found by the ``ClaimsTable("<chapter>")`` call in its source.
"""

from __future__ import annotations

import html
import json
import re
from pathlib import Path

from docutils import nodes
from sphinx.util.docutils import SphinxDirective

VERDICTS = ("holds", "inconclusive", "not at this scale", "contradicted")
_TABLE_CALL = re.compile(r"ClaimsTable\(\s*[\"']([^\"']+)[\"']")


class claims_summary(nodes.General, nodes.Element):
    pass


class ClaimsSummaryDirective(SphinxDirective):
    has_content = False

    def run(self):
        return [claims_summary("")]


def _badge(verdict: str) -> str:
    return f'<span class="verdict-badge verdict-{verdict.replace(" ", "-")}">{html.escape(verdict)}</span>'


def _chapter_pages(app) -> dict[str, str]:
    """chapter id -> docname of the page whose source creates its ClaimsTable."""
    pages = {}
    for docname in sorted(app.env.found_docs):
        path = Path(app.env.doc2path(docname))
        if path.suffix not in (".md", ".ipynb") or not path.exists():
            continue
        for chapter in _TABLE_CALL.findall(path.read_text(encoding="utf-8")):
            pages.setdefault(chapter, docname)
    return pages


def summary_html(tables: list[dict], link) -> str:
    """The matrix and the per-claim list as HTML; ``link(chapter, anchor)`` gives a row's URL or None."""
    out = ['<div class="claims-summary">', '<table class="claims-matrix"><thead><tr><th>chapter (scale)</th>']
    out += [f"<th>{_badge(v)}</th>" for v in VERDICTS] + ["<th>claims</th></tr></thead><tbody>"]
    totals = dict.fromkeys(VERDICTS, 0)
    for data in tables:
        counts = dict.fromkeys(VERDICTS, 0)
        claims = [r for r in data["claims"] if r.get("kind", "thesis") == "thesis"]
        for row in claims:
            counts[row["verdict"]] += 1
            totals[row["verdict"]] += 1
        checks = len(data["claims"]) - len(claims)
        out.append(f'<tr><th><a href="#{html.escape(_section_id(data["chapter"]))}">{html.escape(_title(data["chapter"]))}'
                   f'</a> ({html.escape(data["scale"])})</th>')
        out += [f'<td class="count{" zero" if not counts[v] else ""}">{counts[v]}</td>' for v in VERDICTS]
        out.append(f'<td class="count">{len(claims)}' + (f' <small>(+{checks} self-check{"s" if checks > 1 else ""})'
                                                          f'</small>' if checks else "") + "</td></tr>")
    out.append("<tr><th>all chapters</th>" + "".join(f'<td class="count">{totals[v]}</td>' for v in VERDICTS)
               + f'<td class="count">{sum(totals.values())}</td></tr></tbody></table>')
    out.append(_machine_html(tables))
    for data in tables:
        out.append(f'<h3 id="{html.escape(_section_id(data["chapter"]))}">{html.escape(_title(data["chapter"]))} '
                   f'<small>({html.escape(data["scale"])} scale)</small></h3><ul class="claims-list">')
        for k, row in enumerate(data["claims"], 1):
            anchor = row.get("anchor") or ""
            url = link(data["chapter"], anchor) if anchor else None
            claim = html.escape(row["claim"])
            text = f'<a href="{html.escape(url)}">{claim}</a>' if url else claim
            seeds = row.get("seeds") or "exact"
            check = ' <span class="claim-kind">self-check, not counted</span>' if row.get("kind") == "self-check" else ""
            kind = ' class="self-check"' if check else ""
            out.append(f'<li{kind}>{_badge(row["verdict"])} {text}{check} '
                       f'<span class="claim-meta">· '
                       f'{html.escape(data["scale"])} scale · {html.escape(seeds)}</span></li>')
        out.append("</ul>")
    out.append("</div>")
    return "".join(out)


def _machine_html(tables: list[dict]) -> str:
    """One paragraph: the CPU and numeric settings the chapters ran (``machine`` in each claims file)."""
    machines = [d["machine"] for d in tables if d.get("machine")]
    if not machines:
        return '<p class="claims-machine">The claims files record no numeric settings (written before thesislib.dispatch).</p>'
    cpus = sorted({m["cpu"]["model"] or m["cpu"]["arch"] for m in machines})
    problems = sorted({p for m in machines for p in m.get("problems", [])})
    pins = machines[0]["dispatch"].get("pins") or {}
    text = (f"Computed on {html.escape(', '.join(cpus))}, with the numeric libraries pinned to "
            f"{html.escape(machines[0]['dispatch'].get('level', ''))} ("
            + html.escape(", ".join(f"{k}={v}" for k, v in pins.items())) + "; thesislib.dispatch): "
            "a rebuild on any CPU at that level gives these numbers.")
    if problems or not pins:
        text = (f"Computed on {html.escape(', '.join(cpus))}, <strong>not under the pinned numeric settings</strong> ("
                + html.escape("; ".join(problems) or "pins off") + "): a rebuild elsewhere may give other numbers.")
    return f'<p class="claims-machine">{text}</p>'


def _title(chapter: str) -> str:
    head, _, rest = chapter.partition("_")
    return f"{head}: {rest.replace('_', ' ')}" if rest else head


def _section_id(chapter: str) -> str:
    return "summary-" + re.sub(r"[^a-z0-9]+", "-", chapter.lower()).strip("-")


def _fill(app, doctree, docname):
    from thesislib.paths import results_dir

    nodes_here = list(doctree.findall(claims_summary))
    if not nodes_here:
        return
    folder = results_dir()
    files = sorted(folder.glob("claims_*.json"))
    pages = _chapter_pages(app)
    tables = [json.loads(p.read_text(encoding="utf-8")) for p in files]

    def link(chapter, anchor):
        if chapter not in pages:
            return None
        return app.builder.get_relative_uri(docname, pages[chapter]) + "#" + anchor

    for node in nodes_here:
        if not files:
            node.replace_self(nodes.paragraph(text=f"No chapter has saved its claims in {folder} yet: build the whole "
                                                   "book (make book) to fill this page."))
            continue
        node.replace_self(nodes.raw("", summary_html(tables, link), format="html"))


def setup(app):
    app.add_node(claims_summary)
    app.add_directive("claims-summary", ClaimsSummaryDirective)
    app.connect("doctree-resolved", _fill)
    return {"version": "0.2", "parallel_read_safe": True, "parallel_write_safe": True}
