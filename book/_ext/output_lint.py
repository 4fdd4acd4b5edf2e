"""Sphinx extension: the output lint of :mod:`thesislib.output_lint` on every executed chapter.

When the build has finished, every executed notebook under ``jupyter_execute/``
(next to the HTML folder) is linted, and each problem is a Sphinx warning; the
book is built with ``-W --keep-going`` (``make book``), so a problem fails the
build after the whole book was written, and names the notebook, the cell and the
rule it broke.
"""

from __future__ import annotations

from pathlib import Path

from sphinx.util import logging

from thesislib.output_lint import lint_paths

_LOG = logging.getLogger(__name__)


def _lint(app, exception):
    if exception is not None:
        return
    executed = Path(app.outdir).parent / "jupyter_execute"
    if not executed.is_dir():
        return
    problems = lint_paths([executed])
    for problem in problems:
        _LOG.warning(f"output lint: {problem}", type="thesislib", subtype="output-lint")
    _LOG.info(f"output lint: {len(problems)} problem(s) in {executed}")


def setup(app):
    app.connect("build-finished", _lint)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
