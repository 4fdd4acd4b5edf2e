"""Build the whole book at smoke scale with warnings as errors, then read it in a real browser.

The browser is Debian's chromium driven by playwright (no browser download):
every page in the table of contents must load, every chapter page must show at
least one figure, typeset equations and its claims table, and no page may show
a traceback or an execution error.
"""

from __future__ import annotations

import functools
import http.server
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parent.parent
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


def _toc_files() -> list[str]:
    toc = yaml.safe_load((REPO / "_toc.yml").read_text(encoding="utf-8"))
    files = [toc["root"]]
    for part in toc.get("parts", []):
        for chapter in part.get("chapters", []):
            files.append(chapter["file"])
            files.extend(section["file"] for section in chapter.get("sections", []))
    return files


@pytest.fixture(scope="module")
def built_book(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("book")
    env = {**__import__("os").environ, "THESISLIB_SCALE": "smoke", "THESISLIB_RESULTS": str(out / "results")}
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


@pytest.mark.slow
def test_every_toc_page_exists(built_book):
    for entry in _toc_files():
        assert (built_book / f"{entry}.html").exists(), f"{entry} from _toc.yml was not built"


@pytest.mark.slow
@pytest.mark.parametrize("entry", _toc_files())
def test_page_loads_cleanly_in_chromium(entry, server, browser):
    page = browser.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    response = page.goto(f"{server}/{entry}.html", wait_until="domcontentloaded")
    assert response is not None and response.ok, f"{entry}: HTTP {response.status if response else 'none'}"
    text = page.inner_text("body")
    assert "Traceback (most recent call last)" not in text, f"{entry} shows a Python traceback"
    assert page.locator(".output.traceback, .output.error, div.cell_output .traceback").count() == 0, (
        f"{entry} shows an execution-error block"
    )
    assert page.locator("h1").count() >= 1, f"{entry} has no title"
    if entry.startswith("notebooks/"):
        figures = page.locator("div.cell_output img")
        assert figures.count() >= 1, f"{entry} shows no figure"
        assert figures.first.evaluate("img => img.complete && img.naturalWidth > 0"), f"{entry}: first figure is broken"
        assert page.locator("table.claims-table").count() == 1, f"{entry} has no claims table"
        assert "smoke scale" in page.inner_text("table.claims-table")
        # MathJax is served by the book itself: equations must typeset without internet access.
        page.wait_for_selector("mjx-container", timeout=20000)
    if entry == "book/reproduction":
        chapters = [e for e in _toc_files() if e.startswith("notebooks/")]
        assert page.locator("table.claims-table").count() == len(chapters), "the report misses a chapter's table"
        assert "smoke scale" in page.inner_text("body")
    page.close()
