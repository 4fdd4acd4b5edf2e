"""Sphinx extension: what a reader of the offline HTML book needs beyond the stock Jupyter Book.

* ``.ipynb`` download: the sphinx-book-theme offers the executed notebook only when a launch
  service (Binder, ...) is configured; this book has none, so the executed notebook is copied
  to ``_sources`` here and the theme's download menu lists it.
* sphinx-thebe is registered twice by Jupyter Book (a console error on every page) and would
  fetch thebe from a CDN; the book has no kernel service, so its scripts are dropped.
* pybullet prints "pybullet build time: ..." on stderr when it is imported; those lines are
  removed from the cell outputs (any other stderr output stays visible).
* the ``build-info`` directive: the scale, machine and package versions of this build.
* the MyST substitution ``{{ scale }}``: the scale this build ran at (figure captions name it).
"""

from __future__ import annotations

import os
import platform
import re
import shutil
from pathlib import Path

from docutils import nodes
from sphinx.util.docutils import SphinxDirective

_NOISE = re.compile(r"^pybullet build time: .*$\n?", re.MULTILINE)
PACKAGES = ("thesislib", "numpy", "scipy", "torch", "gpytorch", "matplotlib", "mujoco", "box2d", "pybullet",
            "gymnasium", "scikit-learn", "dask", "jupyter-book", "myst-nb", "sphinx", "sphinx-book-theme")


def _drop_noise(app, doctree):
    for block in list(doctree.findall(nodes.literal_block)):
        if "stderr" not in block.get("classes", []):
            continue
        text = block.astext()
        cleaned = _NOISE.sub("", text)
        if cleaned == text:
            continue
        if cleaned.strip():
            block.children = [nodes.Text(cleaned)]
            block.rawsource = cleaned
        else:
            block.parent.remove(block)


def _page_context(app, pagename, templatename, context, doctree):
    # the executed notebook of a MyST-markdown chapter, for the theme's download menu
    ntbk = Path(app.outdir).parent / "jupyter_execute" / f"{pagename}.ipynb"
    if ntbk.exists() and str(context.get("sourcename", "")).endswith((".md", ".md.txt")):
        target = Path(app.outdir) / "_sources" / f"{pagename}.ipynb"
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ntbk, target)
        context["ipynb_source"] = f"{pagename}.ipynb"
    # sphinx-thebe: no kernel service behind this book
    scripts = context.get("script_files")
    if scripts is not None:
        keep = []
        for js in scripts:
            name = str(js)
            body = getattr(js, "attributes", {}).get("body", "") if hasattr(js, "attributes") else ""
            if "thebe" in name or "THEBE_JS_URL" in body:
                continue
            keep.append(js)
        context["script_files"] = keep
    css = context.get("css_files")
    if css is not None:
        context["css_files"] = [c for c in css if "thebe" not in str(c)]


def _versions() -> list[tuple[str, str]]:
    from importlib import metadata

    out = []
    for name in PACKAGES:
        try:
            out.append((name, metadata.version(name)))
        except metadata.PackageNotFoundError:
            out.append((name, "not installed"))
    return out


class BuildInfoDirective(SphinxDirective):
    """A table: scale, Python, machine, and the versions of the packages the book runs on."""

    has_content = False

    def run(self):
        from thesislib import scale as _scale

        rows = [
            ("scale (THESISLIB_SCALE)", _scale.current()),
            ("chapter 5 runs (THESISLIB_RUNS)", os.environ.get("THESISLIB_RUNS", "").strip() or "computed in the build"),
            ("Python", platform.python_version()),
            ("machine", f"{platform.machine()}, {os.cpu_count()} logical cores, {platform.system()} {platform.release()}"),
            ("processor", _cpu_name()),
        ] + [(f"package {name}", version) for name, version in _versions()]
        table = nodes.table(classes=["build-info"])
        group = nodes.tgroup(cols=2)
        table += group
        group += nodes.colspec(colwidth=35)
        group += nodes.colspec(colwidth=65)
        body = nodes.tbody()
        group += body
        for key, value in rows:
            row = nodes.row()
            row += nodes.entry("", nodes.paragraph(text=key))
            row += nodes.entry("", nodes.paragraph(text=str(value)))
            body += row
        return [table]


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _scale_substitution(app, config):
    from thesislib import scale as _scale

    subs = dict(getattr(config, "myst_substitutions", None) or {})
    subs.setdefault("scale", _scale.current())
    config.myst_substitutions = subs


def setup(app):
    app.connect("config-inited", _scale_substitution)
    app.connect("doctree-read", _drop_noise)
    app.connect("html-page-context", _page_context, priority=500)
    app.add_directive("build-info", BuildInfoDirective)
    return {"version": "0.1", "parallel_read_safe": True, "parallel_write_safe": True}
