"""Screenshots of a built book for issue 43's before/after review (Debian's chromium through playwright).

    python docs/review/issue-43/shoot.py BUILD_HTML PREFIX   # e.g. _build/book/_build/html after

Each shot opens one page at one width (1280 px: a laptop, 390 px: a phone; 900 or 844 px high), scrolls
the named element to the top of the screen (none: the page's top) and saves the screen as
``PREFIX-<name>-<width>.png`` beside this script. A shot whose element the build lacks is skipped and
said so (a "before" build has no gallery).
"""

from __future__ import annotations

import functools
import http.server
import shutil
import sys
import threading
from pathlib import Path

HERE = Path(__file__).resolve().parent
CH5 = "notebooks/ch5_policy_manifold_search"
#: (name, page, CSS selector to scroll to or None, widths): one per point of the issue
SHOTS = [
    ("p1-figure", "notebooks/ch2_background", "figure img", (1280, 390)),
    ("p2-landing", "book/intro", "div.results-summary", (1280, 390)),
    ("p2-landing-top", "book/intro", None, (1280,)),
    ("p2-ch5-top", CH5, None, (1280, 390)),
    ("p3-reproduction", "book/reproduction", None, (1280, 390)),
    ("p4-claims-caption", CH5, "table.claims-table caption", (1280,)),
    ("p5-opening-box", CH5, "div.admonition", (1280,)),
    ("p6-sweep-prose", CH5, "#how-sensitive-each-scaling-is-to", (1280,)),
    ("p7-archives", CH5, "#fig-ch5-archives", (1280, 390)),
    ("p7-gallery", CH5, "#fig-ch5-gallery", (1280, 390)),
    ("p7-precomputed-archives", CH5, "#fig-ch5-precomputed-archives", (1280,)),
    ("p8-glossary", "book/glossary", None, (1280,)),
    ("p9-ch5-code", CH5, "#poms-against-the-baselines-fig-5-3", (1280,)),
    ("p10-execution", "book/execution", "table", (1280,)),
    ("p10-growth-axes", CH5, "#fig-ch5-growth", (1280,)),
]


def main(html_dir: str, prefix: str) -> None:
    from playwright.sync_api import sync_playwright

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args, **kwargs):
            pass

    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Quiet, directory=html_dir))
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    server = f"http://127.0.0.1:{httpd.server_address[1]}"
    chromium = shutil.which("chromium") or "/usr/bin/chromium"
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, headless=True, args=["--no-sandbox", "--disable-gpu"])
        for name, page_name, selector, widths in SHOTS:
            for width in widths:
                page = browser.new_page(viewport={"width": width, "height": 900 if width > 500 else 844})
                page.route("**/*", lambda r: r.continue_() if r.request.url.startswith((server, "data:"))
                           else r.abort())
                page.goto(f"{server}/{page_name}.html", wait_until="load")
                page.wait_for_timeout(500)
                if selector:
                    target = page.locator(selector)
                    if target.count() == 0:
                        print(f"{name}: {page_name} has no {selector}; skipped")
                        page.close()
                        continue
                    target.first.evaluate("e => window.scrollTo(0, e.getBoundingClientRect().top + window.scrollY"
                                          " - 60)")
                    page.wait_for_timeout(200)
                out = HERE / f"{prefix}-{name}-{width}.png"
                page.screenshot(path=str(out))
                print(out.name)
                page.close()
        browser.close()
    httpd.shutdown()


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
