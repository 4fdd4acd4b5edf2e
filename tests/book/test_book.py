"""Build the whole book at smoke scale with warnings as errors, then read it in a real browser.

The browser is Debian's chromium driven by playwright (no browser download). Every page in
the table of contents must load with no request to a host other than the local server, no
console error, no traceback or execution error, and nothing (output, code, table or display
equation) wider than the text column. Every chapter shows figures that are numbered, captioned
and have alternative text, typeset equations and its claims table; the reproduction page sums
them up and links to each row; the precomputed sliders move their figures.

``THESISLIB_BOOK_HTML=<folder>`` checks an existing build instead (e.g. the book-scale build,
``_build/book/_build/html``) and skips the smoke build.
"""

from __future__ import annotations

import functools
import http.server
import json
import os
import re
import shutil
import subprocess
import sys
import threading
import urllib.parse
from pathlib import Path

import pytest
import yaml

from thesislib.paths import REPO_ROOT

REPO = REPO_ROOT
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]
MAX_IMAGE_BYTES = 500_000
SLIDER_PAGES = ("notebooks/ch2_background", "notebooks/ch3_informed_search",
                "notebooks/ch5_policy_manifold_search")
VERDICTS = ("holds", "inconclusive", "undecidable", "not at this scale", "contradicted")

# Everything on the page that must fit the text column.
_WIDE_JS = """() => {
  const col = document.querySelector('article.bd-article') || document.querySelector('main');
  const box = col.getBoundingClientRect();
  const out = [];
  const sel = 'div.cell_output > *, div.cell_input pre, mjx-container[display="true"], table, div.frame-slider img';
  for (const el of document.querySelectorAll(sel)) {
    const r = el.getBoundingClientRect();
    if (r.width === 0) continue;
    // code and printed text keep their lines and scroll inside their own box (issue 23: wrapped Python
    // reads as wrongly indented); the box itself must stay inside the column
    const scrolls = el.matches('pre') && getComputedStyle(el).overflowX === 'auto';
    if ((!scrolls && el.scrollWidth > el.clientWidth + 2) || r.right > box.right + 2 || r.left < box.left - 2) {
      const label = el.closest('[id]') ? el.closest('[id]').id : '';
      out.push(`${el.tagName.toLowerCase()}.${String(el.className).slice(0, 40)} in #${label}: ` +
               `${Math.round(Math.max(el.scrollWidth, r.width))} px, column ${Math.round(box.width)} px`);
    }
  }
  return out;
}"""

_FIGURES_JS = """() => {
  const bad = [];
  for (const img of document.querySelectorAll('div.cell_output img, div.frame-slider img')) {
    const fig = img.closest('figure');
    const alt = (img.getAttribute('alt') || '').trim();
    const cap = fig ? fig.querySelector('figcaption') : null;
    const num = cap ? cap.querySelector('.caption-number') : null;
    if (!fig || !cap || !num || cap.innerText.trim().length < 20)
      bad.push('no numbered caption: ' + img.src.slice(0, 60));
    if (alt.length < 10 || /\\.(png|jpe?g|svg)$/i.test(alt)) bad.push('no alt text: ' + img.src.slice(0, 60));
  }
  return bad;
}"""


def _toc_files() -> list[str]:
    toc = yaml.safe_load((REPO / "_toc.yml").read_text(encoding="utf-8"))
    files = [toc["root"]]
    for part in toc.get("parts", []):
        for chapter in part.get("chapters", []):
            files.append(chapter["file"])
            files.extend(section["file"] for section in chapter.get("sections", []))
    return files


CHAPTERS = [e for e in _toc_files() if e.startswith("notebooks/")]


@pytest.fixture(scope="module")
def built_book(tmp_path_factory) -> Path:
    given = os.environ.get("THESISLIB_BOOK_HTML", "").strip()
    if given:
        html = Path(given).resolve()
        assert (html / "index.html").exists(), f"THESISLIB_BOOK_HTML={given} holds no built book"
        return html
    out = tmp_path_factory.mktemp("book")
    env = {**os.environ, "THESISLIB_SCALE": "smoke", "THESISLIB_RESULTS": str(out / "results")}
    jb = Path(sys.executable).parent / "jupyter-book"
    proc = subprocess.run(
        [str(jb), "build", str(REPO), "--path-output", str(out), "-W", "--keep-going"],
        env=env,
        capture_output=True,
        text=True,
        timeout=1800,
    )
    assert proc.returncode == 0, f"book build failed:\n{proc.stdout[-8000:]}\n{proc.stderr[-4000:]}"
    html = out / "_build" / "html"
    assert (html / "index.html").exists()
    return html


@pytest.fixture(scope="module")
def scale_of_build(built_book) -> str:
    text = (built_book / "book" / "reproduction.html").read_text(encoding="utf-8")
    # the claims matrix names each chapter's scale ("... (book)"); the designs table below it names every scale
    found = set(re.findall(r"</a> \((smoke|book|full)\)</th>", text))
    if len(found) != 1:
        pytest.fail(f"the reproduction page's claims matrix names no single scale: {sorted(found)}")
    return found.pop()


@pytest.fixture(scope="module")
def server(built_book):
    class QuietHandler(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args, **kwargs):
            pass

    handler = functools.partial(QuietHandler, directory=str(built_book))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    if not Path(CHROMIUM).exists():
        pytest.fail("chromium is not installed: `make test` installs Debian's chromium package")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_FLAGS)
        yield b
        b.close()


class Visit:
    """A page opened in chromium, with every console error, page error, failed response and
    request to another host recorded (such requests are blocked, so the test never waits on them)."""

    def __init__(self, browser, server, entry, width: int = 1280):
        self.page = browser.new_page(viewport={"width": width, "height": 900})
        self.problems: list[str] = []
        self.outside: list[str] = []
        page = self.page
        page.on("console", lambda m: self.problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
        page.on("pageerror", lambda exc: self.problems.append(f"page error: {exc}"))
        page.on("response", lambda r: self.problems.append(f"HTTP {r.status}: {r.url}") if r.status >= 400 else None)

        def route(r):
            url = r.request.url
            if url.startswith(server) or url.startswith(("data:", "blob:", "about:")):
                r.continue_()
            else:
                self.outside.append(url)
                r.abort()

        page.route("**/*", route)
        self.response = page.goto(f"{server}/{entry}.html", wait_until="load")
        page.wait_for_timeout(800)  # late scripts, favicon

    def close(self):
        self.page.close()


@pytest.mark.slow
def test_every_toc_page_exists(built_book):
    for entry in _toc_files():
        assert (built_book / f"{entry}.html").exists(), f"{entry} from _toc.yml was not built"


@pytest.mark.slow
def test_no_image_is_larger_than_500_kb_and_notebooks_can_be_downloaded(built_book):
    big = [(p.name, p.stat().st_size) for p in (built_book / "_images").glob("*") if p.stat().st_size > MAX_IMAGE_BYTES]
    assert not big, f"images over {MAX_IMAGE_BYTES} bytes: {big}"
    for entry in CHAPTERS:
        nb = built_book / "_sources" / f"{entry}.ipynb"
        assert nb.exists(), f"{entry}: no executed notebook to download"
        assert json.loads(nb.read_text(encoding="utf-8"))["cells"], f"{nb} is empty"
        page = (built_book / f"{entry}.html").read_text(encoding="utf-8")
        assert f"{Path(entry).name}.ipynb" in page, f"{entry}: the download menu lacks the .ipynb"


#: a folder of the machine that built the book (a reader's own is elsewhere): no page or notebook names one
_MACHINE_PATH = re.compile(r"(?<![\w.:/])/(?:work|root|home|tmp|Users|private|var/folders)/[\w.+-]+")


@pytest.mark.slow
def test_no_page_names_a_folder_of_the_building_machine(built_book):
    found = {}
    for path in [*built_book.rglob("*.html"), *(built_book / "_sources").glob("**/*.ipynb")]:
        hits = sorted(set(_MACHINE_PATH.findall(path.read_text(encoding="utf-8", errors="replace"))))
        if hits:
            found[str(path.relative_to(built_book))] = hits[:3]
    assert not found, f"pages name folders of the machine that built them: {found}"


@pytest.mark.slow
@pytest.mark.parametrize("entry", _toc_files())
def test_page_loads_cleanly_in_chromium(entry, server, browser, scale_of_build):
    visit = Visit(browser, server, entry)
    page = visit.page
    try:
        response = visit.response
        assert response is not None and response.ok, f"{entry}: HTTP {response.status if response else 'none'}"
        if page.locator("mjx-container, .math").count():
            page.wait_for_selector("mjx-container", timeout=20000)
        assert not visit.outside, f"{entry} requests other hosts: {sorted(set(visit.outside))}"
        assert not visit.problems, f"{entry}: {visit.problems}"
        text = page.inner_text("body")
        assert "Traceback (most recent call last)" not in text, f"{entry} shows a Python traceback"
        assert page.locator(".output.traceback, .output.error, div.cell_output .traceback").count() == 0, (
            f"{entry} shows an execution-error block"
        )
        assert "pybullet build time" not in text, f"{entry} shows pybullet's stderr line"
        assert page.locator("h1").count() >= 1, f"{entry} has no title"
        wide = page.evaluate(_WIDE_JS)
        assert not wide, f"{entry}: wider than the column: {wide[:8]}"
        bad_figures = page.evaluate(_FIGURES_JS)
        assert not bad_figures, f"{entry}: {bad_figures[:8]}"
        # ipywidgets have no kernel in the HTML: they must not leave an empty output behind
        assert page.locator("div.cell_output .jupyter-widgets, script[type='application/vnd.jupyter.widget-view+json']"
                            ).count() == 0, f"{entry} shows an (empty) ipywidget output"
        if entry.startswith("notebooks/"):
            figures = page.locator("div.cell_output img")
            assert figures.count() >= 1, f"{entry} shows no figure"
            assert figures.first.evaluate("img => img.complete && img.naturalWidth > 0"), (
                f"{entry}: first figure is broken"
            )
            captions = page.locator("figure figcaption").all_inner_texts()
            assert captions and all(f"{scale_of_build} scale" in c for c in captions), (
                f"{entry}: a caption does not name the scale: {[c for c in captions if 'scale' not in c][:3]}"
            )
            # the thesis' claims; self-checks apart; a section's excerpt of rows (claims-excerpt) repeats some
            main = "table.claims-table:not(.claims-table-self-checks):not(.claims-excerpt)"
            assert page.locator(main).count() == 1, f"{entry} has no claims table"
            assert page.locator("table.claims-table-self-checks").count() <= 1
            assert f"{scale_of_build} scale" in page.inner_text(main)
            rows = page.locator("table.claims-table:not(.claims-excerpt) tbody tr")
            assert rows.count() >= 2
            for i in range(rows.count()):
                row = rows.nth(i)
                assert row.get_attribute("id"), f"{entry}: claims row {i + 1} has no anchor"
                cells = row.locator("td").all_inner_texts()
                assert cells[-1].split("\n")[0].strip() in VERDICTS, f"{entry} row {i + 1}: {cells[-1]!r}"
                assert cells[-2].strip(), f"{entry} row {i + 1} does not say its seeds"
            # a section's excerpt: each row links to the row of the chapter's table it repeats, same verdict
            for link in page.locator("table.claims-excerpt tbody tr").all():
                target = link.locator("td a").first.get_attribute("href")
                row = page.locator(f"{main} tr{target}")
                assert target.startswith("#claim-") and row.count() == 1, f"{entry}: excerpt links to {target!r}"
                said = link.locator(".verdict-badge").inner_text()
                assert row.locator(".verdict-badge").inner_text() == said, f"{entry}: {target} is not {said!r}"
            # the chapter opens with what it shows and what it cost in this build, and ends with what held
            frame = page.locator("div.chapter-frame")
            assert frame.count() == 1, f"{entry} has no opening box"
            assert frame.bounding_box()["y"] < figures.first.bounding_box()["y"], (
                f"{entry}: the opening box is not first"
            )
            cost = frame.locator("p.chapter-cost").inner_text()
            assert re.search(r"took \d[\d.]* (s|minutes) when they last ran", cost), f"{entry}: {cost!r}"
            summary = page.locator("div.chapter-summary")
            assert summary.count() == 1, f"{entry} has no closing summary"
            assert summary.bounding_box()["y"] > page.locator(main).bounding_box()["y"]
            counted = int(re.match(r"(\d+) claims? of the thesis", summary.inner_text()).group(1))
            named = summary.locator("ul li a").count()
            precomputed = summary.locator("p", has_text="From precomputed").locator("a").count()
            judged = page.locator(f"{main} tbody tr").count()
            assert counted == named and counted + precomputed == judged, (
                f"{entry}: the summary counts {counted}, names {named} (+{precomputed} precomputed) claims; "
                f"the table has {judged} rows")
            # findings first (issue 43): the chapter's verdicts in sentences above everything else, the same rows
            found = page.locator("div.chapter-findings")
            assert found.count() == 1 and found.bounding_box()["y"] < frame.bounding_box()["y"], (
                f"{entry}: no findings box above the opening box")
            rows_said = re.search(r"(?:Of|None of) the (\d+) rows", found.inner_text())
            assert rows_said and int(rows_said.group(1)) == judged, f"{entry}: {found.inner_text()[:200]!r}"
            badges = page.locator(f"{main} td.verdict .verdict-badge").all_inner_texts()
            assert found.locator("li").count() == sum(v in ("holds", "contradicted") for v in badges)
            # one count (issue 43): the table's caption says what the summary says, built and precomputed apart
            caption = page.locator(f"{main} caption").inner_text()
            said = re.search(r"\((\d+) judged by this build: ([^;)]*)(?:; (\d+) from precomputed runs, not rerun by "
                             r"this build: ([^)]*))?\)", caption)
            text = summary.inner_text()
            tally = re.search(r"judged by this build at \w+ scale:\s*(.*?)\.", text).group(1)
            pre_tally = re.search(r"From precomputed runs \([^)]*\): (.*?)\.", text)
            assert said and int(said.group(1)) == counted and said.group(2) == tally, (
                f"{entry}: the caption counts {caption!r}, the summary {tally!r} of {counted}")
            assert int(said.group(3) or 0) == precomputed and (said.group(4) or None) == (
                pre_tally.group(1) if pre_tally else None), f"{entry}: precomputed {caption!r} against {text[:300]!r}"
            # figures are PNGs at twice the size they are shown at (sharp on high-density screens)
            sizes = figures.evaluate_all("imgs => imgs.filter(i => !i.closest('.frame-slider'))"
                                         ".map(i => [i.naturalWidth, i.getBoundingClientRect().width, "
                                         "i.src.slice(-40)])")
            soft = [s for s in sizes if s[1] > 0 and s[0] < 1.8 * s[1]]
            assert not soft, f"{entry}: figures drawn at less than twice their shown size: {soft[:3]}"
    finally:
        visit.close()


#: what on a page may be wider than a phone: blocks that scroll inside themselves (code, the claims matrix,
#: result tables, display maths) and the theme's hidden side bars
_UNCLIPPED = """() => { const out = []; document.querySelectorAll('article *').forEach(e => {
  const r = e.getBoundingClientRect(); if (r.right <= window.innerWidth + 2 || r.width == 0) return;
  let a = e.parentElement; while (a) { if (getComputedStyle(a).overflowX != 'visible') return; a = a.parentElement; }
  out.push(e.tagName + '.' + e.className + ': ' + (e.textContent || '').trim().slice(0, 50)); });
  return out.slice(0, 5); }"""


#: every shown picture's aspect ratio against its file's: [src, shown w/h, file w/h] of those that differ by
#: more than 2 % (a height kept from the picture's own size while the column shrinks its width: issue 43)
_ASPECT_JS = """() => [...document.querySelectorAll('article img')].filter(i => i.complete && i.naturalWidth > 0)
  .map(i => { const r = i.getBoundingClientRect();
    return [i.src.split('/').pop().slice(-40), r.width / Math.max(r.height, 1),
            i.naturalWidth / i.naturalHeight, r.width]; })
  .filter(([, shown, file, w]) => w > 0 && Math.abs(shown / file - 1) > 0.02)
  .map(([src, shown, file]) => `${src}: shown ${shown.toFixed(3)}, file ${file.toFixed(3)}`)"""


@pytest.mark.slow
@pytest.mark.parametrize("width", [1280, 390])
@pytest.mark.parametrize("entry", _toc_files())
def test_pictures_keep_their_aspect_ratio(entry, width, server, browser):
    """Every picture is shown with its file's aspect ratio at a desktop and a phone width (its height
    follows its width, whatever size the notebook's output asked for)."""
    visit = Visit(browser, server, entry, width=width)
    try:
        visit.page.evaluate("() => Promise.all([...document.images].map(i => i.decode().catch(() => null)))")
        distorted = visit.page.evaluate(_ASPECT_JS)
        assert not distorted, f"{entry} at {width} px: pictures stretched: {distorted[:5]}"
    finally:
        visit.close()


@pytest.mark.slow
@pytest.mark.parametrize("entry", _toc_files())
def test_no_page_scrolls_sideways_on_a_phone(entry, server, browser):
    """At 390 px (a phone) nothing in a page's text column is wider than the screen: tables become blocks
    or scroll inside themselves, long names break, equations scroll in their own box."""
    visit = Visit(browser, server, entry, width=390)
    try:
        wide = visit.page.evaluate(_UNCLIPPED)
        assert not wide, f"{entry} at 390 px: wider than the screen: {wide}"
    finally:
        visit.close()


#: the narrowest a claims cell may be drawn (px): on a phone the rows become cards (issue 23: the
#: "Measured" column had shrunk to 1-3 characters a line)
MIN_CLAIMS_CELL_PX = {1280: 60, 390: 250}  # cells and the tables' captions


@pytest.mark.slow
@pytest.mark.parametrize("width", sorted(MIN_CLAIMS_CELL_PX))
@pytest.mark.parametrize("entry", CHAPTERS)
def test_claims_cells_keep_a_readable_width(entry, width, server, browser):
    visit = Visit(browser, server, entry, width=width)
    try:
        cells = visit.page.locator("table.claims-table td, table.claims-table caption").evaluate_all(
            "els => els.filter(e => e.innerText.trim().length > 3)"
            ".map(e => [Math.round(e.getBoundingClientRect().width), e.innerText.slice(0, 30)])")
        assert cells, f"{entry}: no claims cells"
        narrow = [c for c in cells if c[0] < MIN_CLAIMS_CELL_PX[width]]
        assert not narrow, (
            f"{entry} at {width} px: claims cells narrower than {MIN_CLAIMS_CELL_PX[width]} px: {narrow[:4]}"
        )
    finally:
        visit.close()


@pytest.mark.slow
def test_reproduction_page_sums_up_and_links_every_row(server, browser, scale_of_build):
    visit = Visit(browser, server, "book/reproduction")
    page = visit.page
    try:
        matrix = page.locator("table.claims-matrix:not(.claims-matrix-precomputed)")
        assert matrix.count() == 1, "no chapter x verdict matrix"
        assert matrix.locator("tbody tr").count() == len(CHAPTERS) + 1  # one row per chapter and the total
        # issue 43: findings first, the counts after them, the precomputed rows' verdicts in a matrix of their
        # own, the build and the machine's settings last
        found = page.locator("div.claims-findings")
        assert found.count() == 1 and found.locator("h4").count() == len(CHAPTERS)
        assert found.bounding_box()["y"] < matrix.bounding_box()["y"], "the findings do not come first"
        pre_lines = page.locator("ul.claims-list li.precomputed:not(.self-check)").count()
        pre_matrix = page.locator("table.claims-matrix-precomputed")
        if pre_lines:
            assert int(pre_matrix.locator("tbody tr").last.locator(".claims-total").inner_text()) == pre_lines
        else:
            assert pre_matrix.count() == 0
        machine = page.locator("p.claims-machine")
        assert machine.bounding_box()["y"] > page.locator("ul.claims-list").last.bounding_box()["y"], (
            "the machine's settings come before the claims")
        built = page.locator("p.claims-build").inner_text()
        assert re.match(r"This build: (commit [0-9a-f]{12}|a folder that is not a git checkout).*, "
                        r"\d{4}-\d\d-\d\d \d\d:\d\d UTC\.$", built), built
        items = page.locator("ul.claims-list li")
        links = page.locator("ul.claims-list li a")
        total = int(matrix.locator("tbody tr").last.locator(".claims-total").inner_text())
        # self-checks and precomputed rows are listed, not counted in the verdicts
        claims_only = page.locator("ul.claims-list li:not(.self-check):not(.precomputed)")
        assert claims_only.count() == total, "the list does not hold one line per counted claim"
        assert items.count() == links.count(), "a line of the list is not linked to its row"
        assert page.locator("ul.claims-list .verdict-badge").count() == items.count()
        assert f"{scale_of_build} scale" in page.inner_text("div.claims-summary")
        # the dashboard comes first, the rules after it; the filters work without a kernel or a CDN
        assert page.locator("div.claims-summary").bounding_box()["y"] < page.locator(
            "h2", has_text="How a verdict is reached").bounding_box()["y"]
        page.uncheck("input[name=claims-verdict][value='holds']")
        hidden = page.locator("ul.claims-list li[data-verdict='holds']:visible").count()
        assert hidden == 0 and f"{items.count() - page.locator('ul.claims-list li[data-verdict=holds]').count()} of " \
            in page.inner_text(".claims-filter-count")
        page.check("input[name=claims-verdict][value='holds']")
        hrefs = [links.nth(i).get_attribute("href") for i in range(links.count())]
        hrefs += found.locator("a").evaluate_all("els => els.map(e => e.getAttribute('href'))")
    finally:
        visit.close()
    seen_pages = set()
    for href in hrefs:
        target, _, anchor = href.partition("#")
        if target in seen_pages:
            continue
        seen_pages.add(target)
        chapter = browser.new_page()
        chapter.goto(f"{server}/book/{target}", wait_until="domcontentloaded")
        assert chapter.locator(f"tr[id='{anchor}']").count() == 1, f"{href} leads to no claims row"
        chapter.close()
    assert len(seen_pages) == len(CHAPTERS)


@pytest.mark.slow
@pytest.mark.parametrize("width", (1280, 390))
def test_landing_page_sums_up_the_results_in_one_screen(width, server, browser):
    """Issue 43: the landing page says what the book found, computed, with the reproduction page's counts,
    each finding linked to its claims row, in one screen of a laptop (under two screens on a phone)."""
    visit = Visit(browser, server, "book/intro", width)
    page = visit.page
    try:
        box = page.locator("div.results-summary")
        assert box.count() == 1, "the landing page has no results summary"
        lines = box.locator("ul.results-chapters > li")
        assert lines.count() == len(CHAPTERS)
        limit = 900 if width > 500 else 2 * 844
        assert box.bounding_box()["height"] <= limit, f"the summary is {box.bounding_box()['height']:.0f} px high"
        said = {}
        for i in range(lines.count()):
            text = lines.nth(i).inner_text()
            said[text.split(" ")[0]] = int(re.search(r"(\d+) claims? at \w+ scale", text).group(1))
        hrefs = box.locator("a").evaluate_all("els => els.map(e => e.getAttribute('href'))")
    finally:
        visit.close()
    visit = Visit(browser, server, "book/reproduction")
    try:
        rows = visit.page.locator("table.claims-matrix:not(.claims-matrix-precomputed) tbody tr")
        counted = {rows.nth(i).locator("th").inner_text().split(" ")[0]:
                   int(rows.nth(i).locator(".claims-total").inner_text()) for i in range(rows.count() - 1)}
    finally:
        visit.close()
    assert said == counted, f"the landing page counts {said}, the reproduction page {counted}"
    assert hrefs, "the summary links to nothing"
    for href in hrefs:
        anchor = href.partition("#")[2]
        chapter = browser.new_page()
        chapter.goto(urllib.parse.urljoin(f"{server}/book/intro.html", href), wait_until="domcontentloaded")
        if anchor:
            assert chapter.locator(f"[id='{anchor}']").count() == 1, f"{href} leads to no claims row"
        chapter.close()


@pytest.mark.slow
def test_execution_page_says_what_this_build_ran(server, browser):
    """Issue 43: the execution table said "Method: cache" and "Status: ran" for every chapter; it says
    whether this build ran each chapter or took it from the cache, and whether it succeeded."""
    visit = Visit(browser, server, "book/execution")
    try:
        heads = visit.page.locator("table thead").first.locator("th").all_inner_texts()
        assert [h.strip() for h in heads] == ["Document", "Last ran", "This build", "Run Time (s)", "Result"], heads
        rows = visit.page.locator("table tbody").first.locator("tr")
        cells = [rows.nth(i).locator("td").all_inner_texts() for i in range(rows.count() - 1)]
        assert len(cells) == len(CHAPTERS)
        assert all(c[2].strip() in ("ran it", "from the cache") and c[4].strip() in ("succeeded", "failed")
                   for c in cells), cells
        assert rows.last.locator("td").nth(2).inner_text().startswith("ran ")
    finally:
        visit.close()


@pytest.mark.slow
@pytest.mark.parametrize("entry", SLIDER_PAGES)
def test_a_slider_moves_its_figure_without_a_kernel(entry, server, browser):
    visit = Visit(browser, server, entry)
    page = visit.page
    try:
        sliders = page.locator("div.frame-slider")
        assert sliders.count() >= 1, f"{entry} has no precomputed slider"
        slider = sliders.first
        img = slider.locator("img")
        before = img.get_attribute("src")
        handle = slider.locator("input[type=range]").first
        top, now = int(handle.get_attribute("max")), int(handle.input_value())
        assert top >= 1, f"{entry}: a slider with one frame"
        handle.evaluate("(s, v) => { s.value = v; s.dispatchEvent(new Event('input')); }", 0 if now else top)
        after = img.get_attribute("src")
        assert after != before, f"{entry}: moving the slider did not change the figure"
        assert slider.locator("output").first.inner_text().strip()
        assert not visit.outside and not visit.problems, f"{entry}: {visit.outside} {visit.problems}"
    finally:
        visit.close()
