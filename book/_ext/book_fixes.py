"""Sphinx extension: what a reader of the offline HTML book needs beyond the stock Jupyter Book.

* ``.ipynb`` download: the sphinx-book-theme offers the executed notebook only when a launch
  service (Binder, ...) is configured; this book has none, so the executed notebook is copied
  to ``_sources`` here and the theme's download menu lists it.
* sphinx-thebe is registered twice by Jupyter Book (a console error on every page) and would
  fetch thebe from a CDN; the book has no kernel service, so its scripts are dropped.
* pybullet prints "pybullet build time: ..." on stderr when it is imported; those lines are
  removed from the cell outputs (any other stderr output stays visible).
* the ``build-info`` directive: the scale, machine and package versions of this build.
* the MyST substitution ``{{ scale }}``: the scale this build ran at (figure captions name it), and the
  budget phrases of :func:`caption_substitutions` (``{{ ch5_core }}``, ``{{ ch4_precomputed }}`` ...): the budgets and
  seeds the captions state beside the thesis'.
"""

from __future__ import annotations

import os
import platform
import re
import shutil
from pathlib import Path

from docutils import nodes
from sphinx.util.docutils import SphinxDirective

from thesislib import scale as _scale
from thesislib.informed.experiment import budget as ch3_budget
from thesislib.paths import REPO_ROOT as REPO
from thesislib.qd.io.precomputed import missing_runs
from thesislib.qd.io.precomputed import read as read_precomputed
from thesislib.qd.studies.chapter4 import collection_budget
from thesislib.qd.studies.chapter4_files import read_partial as read_ch4
from thesislib.qd.studies.chapter5 import chapter5_plan
from thesislib.qd.studies.chapter5_report import THESIS_EVALUATIONS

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
            ("chapter 5 runs (THESISLIB_RUNS)",
             os.environ.get("THESISLIB_RUNS", "").strip() or "computed in the build"),
            ("Python", platform.python_version()),
            ("machine", f"{platform.machine()}, {os.cpu_count()} logical cores, "
                        f"{platform.system()} {platform.release()}"),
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


#: the book's budget phrases for figure captions: what each chapter ran, beside the thesis' (issue 23).
#: Captions are written in the notebooks' cell metadata, so they take these as MyST substitutions
#: (``{{ ch5_core }}`` ...), computed here from the chapters' plans at the build's scale: no budget in a
#: caption is typed in.
def _n(x: float) -> str:
    return f"{x:,.0f}"


def _seeds(n: int) -> str:
    return f"{n} seed" + ("" if n == 1 else "s")


def caption_substitutions(scale: str | None = None, runs: str = "") -> dict[str, str]:
    """``{name: phrase}`` for ``scale`` (default: the current one). ``runs``: the ``THESISLIB_RUNS`` folder
    chapter 5 reads instead of running (then its phrases say so: the runs' budgets are in its tables)."""
    scale = _scale.current() if scale is None else _scale.validate(scale)
    b3 = ch3_budget(scale)
    b4 = collection_budget(scale)
    plan = chapter5_plan(scale)
    core = {env: st for st in plan.studies if st.name.startswith("core") for env in st.envs}
    small = plan.study("sweep")
    thesis5 = f"thesis: 5 seeds, {_n(THESIS_EVALUATIONS)} evaluations per run"
    core_runs = ", ".join(f"{_seeds(st.seeds)} and {_n(st.budget.evaluations)} evaluations per run on {env}"
                          for env, st in core.items())
    from thesislib.qd.methods.registry import display_name

    def listed(names) -> str:
        names = [display_name(n) for n in names]
        return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]

    core_methods = list(dict.fromkeys(m for st in plan.studies if st.name.startswith("core") for m in st.methods))
    smalls = [st for st in plan.studies if st.name in ("small", "pairs")]
    subs = {
        "ch5_core_what": f"{listed(core_methods)} on {listed(core)}",
        "ch5_small_what": "; ".join(f"{listed(st.methods)} on {listed(st.envs)}" for st in smalls),
        "ch3_2link": f"{_seeds(b3.seeds_2link)}, {b3.trials_2link} trials on a {b3.res_2link}×{b3.res_2link} grid "
                     "(thesis: 150 trials on 150×150)",
        "ch3_5link": f"{_seeds(b3.seeds_5link)}, {b3.trials_5link} trials (thesis: 300)",
        "ch3_small": f"{_seeds(b3.seeds_small)}, {b3.trials_small} trials (thesis: one run of 70)",
        "ch4_collection": f"{_seeds(b4.seeds)} per add condition, {_n(b4.evaluations)} evaluations per collection "
                          "(thesis: 5 seeds, 2,000,000)",
        "ch5_core": f"{core_runs} ({thesis5})",
        "ch5_small": f"{_seeds(small.seeds)}, {_n(small.budget.evaluations)} evaluations per run ({thesis5})",
    }
    files = sorted((REPO / "book" / "precomputed").glob("*.json"))
    ch4 = []
    for f in sorted((REPO / "book" / "precomputed" / "chapter4").glob("*.json")):
        entries, _, missing = read_ch4(f)
        # a study still being made in parts: chapter 4's notebook shows it (and its caption names it) once complete
        if missing:
            continue
        conditions = {e["condition"] for e in entries}
        seeds = {e["seed"] for e in entries}
        evals = sorted({e["evaluations"] for e in entries})
        stop = entries[0].get("stop_size")
        spent = (f"{' / '.join(map(_n, evals))} evaluations per collection" if stop is None else
                 f"each run until {_n(stop)} elites ({_n(evals[0])}–{_n(evals[-1])} evaluations)")
        ch4.append(f"{f.name}: {len(conditions)} add conditions × {_seeds(len(seeds))}, {spent}")
    subs["ch4_precomputed"] = ("; ".join(ch4) + " (thesis: 5 seeds, 2,000,000)") if ch4 else "none committed"
    pre = []
    for f in files:
        runs_f, prov = read_precomputed(f)
        evals = sorted({r["log"][-1]["evaluations"] for r in runs_f})
        missing = missing_runs(f)  # a study made in parts: how much of it the file holds
        held = f" ({len(runs_f)} of its plan's {len(runs_f) + len(missing)} runs)" if missing else ""
        pre.append(f"{f.name}: {_seeds(prov['seeds'])}, {' / '.join(map(_n, evals))} evaluations per run{held}")
    subs["ch5_precomputed"] = ("; ".join(pre) + f" ({thesis5})") if pre else "none committed"
    if runs:
        subs["ch5_core"] = subs["ch5_small"] = "runs read from THESISLIB_RUNS (their budgets and seeds: see the tables)"
    return subs


def _scale_substitution(app, config):
    subs = dict(getattr(config, "myst_substitutions", None) or {})
    subs.setdefault("scale", _scale.current())
    for name, phrase in caption_substitutions(runs=os.environ.get("THESISLIB_RUNS", "").strip()).items():
        subs.setdefault(name, phrase)
    config.myst_substitutions = subs


_EXEC_HEADER = ["Document", "Modified", "Method", "Run Time (s)", "Status"]
#: the book scale's bound on a cold build (README, intro): the execution table sets its total against it
BOUND_MINUTES = 45


def _exec_table(app, doctree, docname):
    """myst-nb's execution table, readable everywhere: instead of its "Method" (the book's execution mode,
    "cache" for every row) whether this build ran the chapter or took it from the cache (the same rule as
    the chapters' cost lines: a chapter ran now if its cells last ran after this build began), the status
    in words (its emoji is a box where no emoji font is installed), a total row, and a caption that sets
    the total against the 45-minute bound."""
    from chapter_frame import ran_now
    from myst_nb.sphinx_ import NbMetadataCollector

    started = getattr(app, "_chapter_frame_started", 0.0)  # set when the builder starts (chapter_frame)
    for table in list(doctree.findall(nodes.table)):
        thead = next(iter(table.findall(nodes.thead)), None)
        if thead is None or [e.astext() for e in thead.findall(nodes.entry)] != _EXEC_HEADER:
            continue
        for entry in thead.findall(nodes.entry):
            for text in list(entry.findall(nodes.Text)):
                renamed = {"Method": "This build", "Status": "Result", "Modified": "Last ran"}.get(text.astext())
                if renamed:
                    text.parent.replace(text, nodes.Text(renamed))
        tbody = next(iter(table.findall(nodes.tbody)))
        total, fresh = 0.0, 0
        rows = list(tbody.findall(nodes.row))
        for row in rows:
            entries = list(row.findall(nodes.entry))
            status = entries[-1]
            for text in list(status.findall(nodes.Text)):
                if text.astext() in ("\u2705", "\u274c"):
                    text.parent.replace(text, nodes.Text("succeeded" if text.astext() == "\u2705" else "failed"))
            data = NbMetadataCollector.get_exec_data(app.env, entries[0].astext().strip()) or {}
            this_build = ran_now(data, started)
            fresh += this_build
            for text in list(entries[2].findall(nodes.Text)):
                text.parent.replace(text, nodes.Text("ran it" if this_build else "from the cache"))
            try:
                total += float(entries[3].astext())
            except ValueError:
                pass
        row = nodes.row()
        for text in ("total", "", f"ran {fresh} of {len(rows)}", f"{total:.0f} ({total / 60:.1f} min)", ""):
            row += nodes.entry("", nodes.paragraph(text=text))
        tbody += row
        if _scale.current() == "book":
            against = (f", {'within' if total / 60 <= BOUND_MINUTES else 'over'} the {BOUND_MINUTES}-minute bound of "
                       "a cold build (which adds starting each kernel and writing the pages)")
        else:
            against = f" at {_scale.current()} scale (the {BOUND_MINUTES}-minute bound is the book scale's)"
        if not table["ids"]:  # a captioned table needs an id (Sphinx numbers captioned tables by it)
            table["ids"].append("execution-statistics")
        table.insert(0, nodes.title(text=(
            f"How long each chapter's cells ran when they last ran: {total / 60:.1f} min in all{against}")))


def setup(app):
    app.connect("config-inited", _scale_substitution)
    app.connect("doctree-resolved", _exec_table)
    app.connect("doctree-read", _drop_noise)
    app.connect("html-page-context", _page_context, priority=500)
    app.add_directive("build-info", BuildInfoDirective)
    return {"version": "0.1", "parallel_read_safe": True, "parallel_write_safe": True}
