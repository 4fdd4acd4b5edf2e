"""Sphinx extension: the ``claims-summary`` directive gathers every chapter's claims.

Each chapter notebook saves its closing table as ``claims_<chapter>.json`` in
``thesislib.paths.results_dir()`` while it runs. The directive leaves a
placeholder; at write time (``doctree-resolved``), after every notebook of the
build has run, it is replaced by

* a matrix chapter x verdict (how many thesis claims of each chapter this build
  computed got each verdict), with each chapter's budget as a share of the
  thesis', its seeds, and its rows from precomputed results (counted apart, so
  no claim is counted twice) and self-checks;
* filters by verdict, chapter and precomputed rows (a few lines of inline
  script, no CDN);
* one line per claim: a coloured verdict badge, the claim linked to its row in
  its chapter (the rows carry ``id="claim-chN-K"``), the thesis' number against
  the measured one, p, seeds and budget; the self-checks of this project apart.

A chapter's page is found by the ``ClaimsTable("<chapter>")`` call in its source.
"""

from __future__ import annotations

import html
import json
import re
from pathlib import Path

from docutils import nodes
from sphinx.util.docutils import SphinxDirective

VERDICTS = ("holds", "inconclusive", "undecidable", "not at this scale", "contradicted")
_TABLE_CALL = re.compile(r"ClaimsTable\(\s*[\"']([^\"']+)[\"']")


class claims_summary(nodes.General, nodes.Element):
    pass


class results_summary(nodes.General, nodes.Element):
    pass


class ClaimsSummaryDirective(SphinxDirective):
    has_content = False

    def run(self):
        return [claims_summary("")]


class ResultsSummaryDirective(SphinxDirective):
    """``results-summary``: the landing page's one-screen summary (:func:`landing_html`)."""

    has_content = False

    def run(self):
        return [results_summary("")]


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


def _is_check(row: dict) -> bool:
    return row.get("kind", "thesis") == "self-check"


def _percent(f: float) -> str:
    return f"{100 * f:.2g} %" if f < 0.1 else f"{100 * f:.0f} %"


def _budget_text(rows: list[dict]) -> str:
    """The chapter's budgets as a fraction of the thesis' (range over its rows), or "—"."""
    fractions = sorted({r["fraction"] for r in rows if r.get("fraction")})
    if not fractions:
        return "—"
    lo, hi = fractions[0], fractions[-1]
    return _percent(lo) if lo == hi else f"{_percent(lo)}–{_percent(hi)}"


def _seeds_text(rows: list[dict]) -> str:
    counts = sorted({int(n) for r in rows for n in re.findall(r"(\d+) seeds?\b", r.get("seeds") or "")})
    if not counts:
        return "exact"
    return f"{counts[0]}" if len(counts) == 1 else ", ".join(map(str, counts))


def _p_text(p) -> str:
    return "" if p is None else f"p = {p:.2g}"


def _line(data: dict, row: dict, link) -> str:
    """One claim as a list item: verdict, claim (linked to its row), thesis against measured, p, seeds, budget."""
    anchor = row.get("anchor") or ""
    url = link(data["chapter"], anchor) if anchor else None
    claim = html.escape(row["claim"])
    text = f'<a href="{html.escape(url)}">{claim}</a>' if url else claim
    meta = [f"thesis: {html.escape(row['thesis'])}", f"measured: {html.escape(row['measured'])}"]
    meta += [html.escape(x) for x in (_p_text(row.get("p")), row.get("seeds") or "exact") if x]
    if row.get("design"):
        floor = row.get("p_min")
        meta.append(html.escape(f"design {row['design']}" + ("" if floor is None else "" if floor == 0 else
                                                              f", smallest reachable p {floor:.2g}")))
    if row.get("budget"):
        meta.append(html.escape(f"{row['budget']} ({_percent(row['fraction'])})" if row.get("fraction")
                                else row["budget"]))
    tags = ""
    if row.get("precomputed"):
        tags += ' <span class="claim-kind">precomputed, not rerun by this build</span>'
    if _is_check(row):
        tags += ' <span class="claim-kind">self-check, not counted</span>'
    classes = " ".join(c for c, on in (("self-check", _is_check(row)), ("precomputed", row.get("precomputed"))) if on)
    return (f'<li class="{classes}" data-verdict="{html.escape(row["verdict"])}" '
            f'data-chapter="{html.escape(data["chapter"])}">{_badge(row["verdict"])} {text}{tags}'
            f'<br><span class="claim-meta">{" · ".join(meta)}</span></li>')


_FILTER_SCRIPT = """
(function () {
  var root = document.currentScript.parentNode;
  var verdicts = root.querySelectorAll('input[name=claims-verdict]');
  var chapter = root.querySelector('select[name=claims-chapter]');
  var pre = root.querySelector('input[name=claims-precomputed]');
  function apply() {
    var on = {};
    verdicts.forEach(function (box) { on[box.value] = box.checked; });
    var shown = 0, all = 0;
    root.querySelectorAll('ul.claims-list li').forEach(function (li) {
      var keep = on[li.dataset.verdict] && (!chapter.value || li.dataset.chapter === chapter.value)
                 && (pre.checked || !li.classList.contains('precomputed'));
      li.hidden = !keep; all += 1; if (keep) { shown += 1; }
    });
    root.querySelectorAll('.claims-section').forEach(function (sec) {
      sec.hidden = !sec.querySelector('li:not([hidden])');
    });
    root.querySelector('.claims-filter-count').textContent = shown + ' of ' + all + ' lines shown';
  }
  verdicts.forEach(function (box) { box.addEventListener('change', apply); });
  chapter.addEventListener('change', apply);
  pre.addEventListener('change', apply);
  apply();
})();
"""


def _matrix_html(tables: list[dict], precomputed: bool) -> str:
    """The chapter x verdict matrix of the rows this build computed (``precomputed=False``, with each
    chapter's budget, seeds and self-checks) or of the rows from precomputed runs (``True``: only the
    chapters that have them; each claim there is judged again on larger runs, so the two tables are
    never added up)."""
    head = "".join(f"<th>{_badge(v)}</th>" for v in VERDICTS)
    if precomputed:
        caption = ("Rows judged on precomputed runs (made from the command line, not rerun by this build), by "
                   "chapter and verdict: the same claims at a larger budget, counted apart")
    else:
        caption = ("The thesis' claims by chapter and verdict in this build; budget: the runs' budget as a share "
                   "of the thesis' (per row on the lines below)")
    out = ['<div class="claims-matrix-wrap"><table class="claims-matrix'
           + (' claims-matrix-precomputed' if precomputed else '') + f'"><caption>{caption}</caption>',
           f"<thead><tr><th>chapter (scale)</th>{head}<th>rows</th><th>budget</th><th>seeds</th></tr></thead><tbody>"]
    totals = dict.fromkeys(VERDICTS, 0)
    shown = 0
    for data in tables:
        claims = [r for r in data["claims"] if not _is_check(r)]
        rows = [r for r in claims if bool(r.get("precomputed")) == precomputed]
        if precomputed and not rows:
            continue
        shown += 1
        counts = dict.fromkeys(VERDICTS, 0)
        for row in rows:
            counts[row["verdict"]] += 1
            totals[row["verdict"]] += 1
        checks = 0 if precomputed else len(data["claims"]) - len(claims)
        out.append(f'<tr><th><a href="#{html.escape(_section_id(data["chapter"]))}">'
                   f'{html.escape(_title(data["chapter"]))}</a> ({html.escape(data["scale"])})</th>')
        out += [f'<td class="count{" zero" if not counts[v] else ""}">{counts[v]}</td>' for v in VERDICTS]
        out.append(f'<td class="count"><span class="claims-total">{len(rows)}</span>'
                   + (f'<br><small>+{checks} self-check{"s" if checks > 1 else ""}</small>' if checks else "")
                   + f'</td><td>{html.escape(_budget_text(rows))}</td><td>{html.escape(_seeds_text(rows))}</td></tr>')
    if precomputed and not shown:
        return ""
    out.append("<tr><th>all chapters</th>" + "".join(f'<td class="count">{totals[v]}</td>' for v in VERDICTS)
               + f'<td class="count"><span class="claims-total">{sum(totals.values())}</span></td><td></td><td></td>'
               "</tr></tbody></table></div>")
    return "".join(out)


def _findings_html(tables: list[dict], link) -> str:
    """What each chapter found, first: the chapter's own findings box (``chapter_frame.findings_html``:
    every claim that held or was contradicted as a sentence, then what stayed undecided), linked to the
    rows in the chapter."""
    from chapter_frame import findings_html

    out = ['<div class="claims-findings">']
    for data in tables:
        out.append(f'<h4 id="{html.escape(_section_id(data["chapter"]))}-found">{html.escape(_title(data["chapter"]))}'
                   f' <small>({html.escape(data["scale"])} scale)</small></h4>')
        out.append(findings_html(data, lambda anchor, c=data["chapter"]: link(c, anchor) or "#"))
    out.append("</div>")
    return "".join(out)


def summary_html(tables: list[dict], link) -> str:
    """The dashboard as HTML: what each chapter found (in sentences), the chapter x verdict matrix of
    this build's rows (with each chapter's budget against the thesis' and its seeds), the same matrix
    for the rows from precomputed runs, the filters, one line per claim by chapter, the self-checks
    apart, and last the build's commit and the machine's numeric settings. ``link(chapter, anchor)``
    gives a row's URL or None.

    No claim is counted twice: rows from precomputed results (which judge the same claims again, at a
    larger budget) have their own matrix, never added to the build's."""
    out = ['<div class="claims-summary">', '<h3 class="claims-part">What each chapter found</h3>',
           _findings_html(tables, link), '<h3 class="claims-part">Counts</h3>', _matrix_html(tables, False),
           _matrix_html(tables, True), '<h3 class="claims-part">Every claim</h3>']
    # the filters
    boxes = "".join(f'<label><input type="checkbox" name="claims-verdict" value="{html.escape(v)}" checked> '
                    f"{_badge(v)}</label>" for v in VERDICTS)
    options = "".join(f'<option value="{html.escape(d["chapter"])}">{html.escape(_title(d["chapter"]))}</option>'
                      for d in tables)
    out.append('<div class="claims-filter"><span>Show:</span>' + boxes
               + f'<label>chapter <select name="claims-chapter"><option value="">all</option>{options}</select></label>'
               '<label><input type="checkbox" name="claims-precomputed" value="1" checked> precomputed rows</label>'
               '<span class="claims-filter-count"></span></div>')
    for data in tables:
        claims = [r for r in data["claims"] if not _is_check(r)]
        if not claims:
            continue
        out.append(f'<section class="claims-section"><h3 id="{html.escape(_section_id(data["chapter"]))}">'
                   f'{html.escape(_title(data["chapter"]))} <small>({html.escape(data["scale"])} scale)</small></h3>'
                   '<ul class="claims-list">' + "".join(_line(data, r, link) for r in claims) + "</ul></section>")
    checks = [(d, r) for d in tables for r in d["claims"] if _is_check(r)]
    if checks:
        out.append('<section class="claims-section"><h3 id="summary-self-checks">Self-checks of this project '
                   '<small>(not claims of the thesis; not counted)</small></h3><ul class="claims-list">'
                   + "".join(_line(d, r, link) for d, r in checks) + "</ul></section>")
    out.append('<h3 class="claims-part">This build</h3>' + build_html(Path(__file__).resolve().parents[2])
               + _machine_html(tables))
    out.append(f"<script>{_FILTER_SCRIPT}</script></div>")
    return "".join(out)


#: at most this many findings per chapter on the landing page (the rest: on the chapter's page)
LANDING_FINDINGS = 3


def _short(claim: str) -> str:
    """A claim without the parenthesis a precomputed row adds to it (its budget is said beside it)."""
    return re.sub(r" \((precomputed|diagnosis)[^()]*(\([^()]*\)[^()]*)*\)$", "", claim)


def landing_html(tables: list[dict], link, chapter_url) -> str:
    """The landing page's results in one screen: per chapter, its verdict counts (this build's rows;
    the precomputed rows apart) and up to :data:`LANDING_FINDINGS` of its claims that held or were
    contradicted, this build's first and the contradicted first, each linked to its row, with a link
    to the chapter's own findings for the rest. ``link(chapter, anchor)``: a row's URL or None;
    ``chapter_url(chapter)``: the chapter page's URL or None."""
    out = ['<div class="results-summary"><ul class="results-chapters">']
    for data in tables:
        thesis = [r for r in data["claims"] if not _is_check(r)]
        if not thesis:
            continue
        built = [r for r in thesis if not r.get("precomputed")]
        pre = [r for r in thesis if r.get("precomputed")]

        def tally(rows):
            return ", ".join(f"{n} {v}" for v in VERDICTS if (n := sum(r["verdict"] == v for r in rows))) or "none"

        decided = sorted((r for r in thesis if r["verdict"] in ("holds", "contradicted")),
                         key=lambda r: (bool(r.get("precomputed")), r["verdict"] != "contradicted"))
        url = chapter_url(data["chapter"])
        name = html.escape(_title(data["chapter"]))
        head = f'<a href="{html.escape(url)}">{name}</a>' if url else name
        plural = "s" if len(built) != 1 else ""
        counts = f"{len(built)} claim{plural} at {html.escape(data['scale'])} scale: {tally(built)}"
        if pre:
            counts += f"; {len(pre)} row{'s' if len(pre) != 1 else ''} on precomputed runs: {tally(pre)}"
        items = []
        for r in decided[:LANDING_FINDINGS]:
            target = link(data["chapter"], r.get("anchor") or "")
            text = html.escape(_short(r["claim"]))
            where = (f" <small>(precomputed runs{', ' + html.escape(r['budget']) if r.get('budget') else ''})</small>"
                     if r.get("precomputed") else "")
            items.append(f'<li>{_badge(r["verdict"])} ' + (f'<a href="{html.escape(target)}">{text}</a>' if target
                                                          else text) + f"{where}</li>")
        more = len(decided) - LANDING_FINDINGS
        if more > 0 and url:
            items.append(f'<li class="results-more"><a href="{html.escape(url)}">{more} more on the chapter\'s '
                         "page</a></li>")
        out.append(f'<li><strong>{head}</strong> <span class="results-counts">{counts}.</span>'
                   + (f'<ul>{"".join(items)}</ul>' if items else "") + "</li>")
    out.append("</ul></div>")
    return "".join(out)


def build_html(repo: Path, now=None) -> str:
    """One line: the commit this build was made from (and whether its files had changed since) and when."""
    import subprocess
    from datetime import datetime, timezone

    def git(*args):
        try:
            out = subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True, timeout=20)
        except (OSError, subprocess.SubprocessError):
            return None
        return out.stdout.strip() if out.returncode == 0 else None

    commit = git("rev-parse", "--short=12", "HEAD")
    dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    when = (now or datetime.now(timezone.utc)).strftime("%Y-%m-%d %H:%M UTC")
    what = (f"commit <code>{html.escape(commit)}</code>" + (" with uncommitted changes" if dirty else "")
            if commit else "a folder that is not a git checkout")
    return f'<p class="claims-build">This build: {what}, {when}.</p>'


def _machine_html(tables: list[dict]) -> str:
    """One paragraph: the CPU and numeric settings the chapters ran (``machine`` in each claims file)."""
    machines = [d["machine"] for d in tables if d.get("machine")]
    if not machines:
        return ('<p class="claims-machine">The claims files record no numeric settings '
                '(written before thesislib.dispatch).</p>')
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
    landing = list(doctree.findall(results_summary))
    if not nodes_here and not landing:
        return
    folder = results_dir()
    files = sorted(folder.glob("claims_*.json"))
    pages = _chapter_pages(app)
    tables = [json.loads(p.read_text(encoding="utf-8")) for p in files]

    def link(chapter, anchor):
        if chapter not in pages:
            return None
        return app.builder.get_relative_uri(docname, pages[chapter]) + "#" + anchor

    def chapter_url(chapter):
        return app.builder.get_relative_uri(docname, pages[chapter]) if chapter in pages else None

    for node in landing:
        if not files:
            node.replace_self(nodes.paragraph(text="This build has no chapter results yet: build the whole book "
                                                   "(make book) to fill this summary."))
            continue
        node.replace_self(nodes.raw("", landing_html(tables, link, chapter_url), format="html"))
    for node in nodes_here:
        if not files:
            node.replace_self(nodes.paragraph(text=f"No chapter has saved its claims in {folder} yet: build the whole "
                                                   "book (make book) to fill this page."))
            continue
        node.replace_self(nodes.raw("", summary_html(tables, link), format="html"))


class ClaimsDesignsDirective(SphinxDirective):
    """``claims-designs``: the registry of designs (:mod:`thesislib.claims.designs`), one line per design:
    the thesis' claim, where it says it, the test, direction, rivals, margin and its source, whether it
    is a claim at convergence, and the smallest p it can reach at each scale (above 0.05: undecidable
    at that scale). A list, so that it wraps in the column on any screen."""

    has_content = False

    def run(self):
        from thesislib.claims import designs

        items = []
        for r in designs.rows():
            meta = [f"test: {r['test']}" + (f" ({r['expect']})" if r["expect"] else "")]
            meta += [f"rivals: {r['rivals']}"] if r["rivals"] else []
            meta += [f"margin: {r['margin']}"] if r["margin"] else []
            meta += ["at convergence"] if r["at_convergence"] else []
            meta.append("smallest p: " + "; ".join(f"{s} {r['p_min'][s] or '—'}" for s in ("smoke", "book", "full")))
            note = f'<br><small>{html.escape(r["note"])}</small>' if r["note"] else ""
            items.append(f'<li id="design-{html.escape(r["key"].replace(".", "-"))}"><code>{html.escape(r["key"])}'
                         f"</code> {html.escape(r['claim'])} <small>({html.escape(r['source'])})</small><br>"
                         f'<span class="claim-meta">{html.escape(" · ".join(meta))}</span>{note}</li>')
        body = (f'<div class="claims-designs"><p>{len(items)} designs, declared in thesislib/claims/designs before the '
                f'runs they judge:</p><ul class="designs-list">{"".join(items)}</ul></div>')
        return [nodes.raw("", body, format="html")]


def setup(app):
    app.add_node(claims_summary)
    app.add_node(results_summary)
    app.add_directive("claims-summary", ClaimsSummaryDirective)
    app.add_directive("results-summary", ResultsSummaryDirective)
    app.add_directive("claims-designs", ClaimsDesignsDirective)
    app.connect("doctree-resolved", _fill)
    return {"version": "0.2", "parallel_read_safe": True, "parallel_write_safe": True}
