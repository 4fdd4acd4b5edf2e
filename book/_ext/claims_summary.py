"""Sphinx extension: the ``claims-summary`` directive gathers every chapter's claims table.

Each chapter notebook saves its closing table as ``claims_<chapter>.json`` in
``thesislib.paths.results_dir()`` while it runs. The directive leaves a
placeholder; the tables are filled in at write time (``doctree-resolved``), after
every notebook of the build has run, so the page always shows this build's numbers.
"""

from __future__ import annotations

import json

from docutils import nodes
from sphinx.util.docutils import SphinxDirective


class claims_summary(nodes.General, nodes.Element):
    pass


class ClaimsSummaryDirective(SphinxDirective):
    has_content = False

    def run(self):
        return [claims_summary("")]


def _table(rows: list[dict]) -> nodes.table:
    table = nodes.table(classes=["claims-table"])
    group = nodes.tgroup(cols=4)
    table += group
    for width in (30, 25, 30, 15):
        group += nodes.colspec(colwidth=width)
    head = nodes.thead()
    group += head
    header = nodes.row()
    for title in ("Thesis claim", "Thesis", "Measured", "Verdict"):
        header += nodes.entry("", nodes.paragraph(text=title))
    head += header
    body = nodes.tbody()
    group += body
    for row in rows:
        r = nodes.row()
        for key in ("claim", "thesis", "measured"):
            r += nodes.entry("", nodes.paragraph(text=row[key]))
        verdict = row["verdict"]
        r += nodes.entry("", nodes.paragraph(text=verdict), classes=["verdict", "verdict-" + verdict.replace(" ", "-")])
        body += r
    return table


def _fill(app, doctree, docname):
    from thesislib.paths import results_dir

    for node in list(doctree.findall(claims_summary)):
        folder = results_dir()
        files = sorted(folder.glob("claims_*.json"))
        content: list[nodes.Node] = []
        if not files:
            content.append(nodes.paragraph(text=f"No chapter has saved its claims in {folder} yet: build the whole "
                                                "book (make book) to fill this page."))
        for path in files:
            data = json.loads(path.read_text(encoding="utf-8"))
            counts: dict[str, int] = {}
            for row in data["claims"]:
                counts[row["verdict"]] = counts.get(row["verdict"], 0) + 1
            summary = ", ".join(f"{n} {v}" for v, n in sorted(counts.items()))
            title = data["chapter"].split("_", 1)[-1].replace("_", " ")
            section = nodes.rubric(text=f"{data['chapter'].split('_', 1)[0]}: {title} ({data['scale']} scale; {summary})")
            content.extend([section, _table(data["claims"])])
        node.replace_self(content)


def setup(app):
    app.add_node(claims_summary)
    app.add_directive("claims-summary", ClaimsSummaryDirective)
    app.connect("doctree-resolved", _fill)
    return {"version": "0.1", "parallel_read_safe": True, "parallel_write_safe": True}
