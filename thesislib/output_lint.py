"""The output lint: what a reader should never see in an executed chapter (issue 23).

``python -m thesislib.output_lint NOTEBOOK.ipynb|FOLDER ...`` lints executed
notebooks and exits 1 if it found a problem; the book build runs it on every
executed chapter (``book/_ext/output_lint.py``, so ``make book`` and the book
test of ``make test`` fail on a problem), and ``tests/book/test_notebooks.py``
on every notebook it executes at smoke scale.

The rules (:data:`RULES`), each on the outputs a reader sees:

``twice``
    the same output twice in a row (a table displayed and then returned as the
    cell's value, say): consecutive outputs of a cell, or the last output of a
    code cell and the first of the next;
``long``
    a text output over :data:`MAX_LINES` lines (a dump, not a result);
``repr``
    a library object's repr left as a cell's last value (``TrialRecord(...)``,
    ``[<matplotlib.lines.Line2D at 0x...>]``): something the cell forgot to
    end with ``;`` or to format;
``maths``
    a control character inside maths (a ``\\t`` in ``"$\\theta$"`` written in a
    plain Python string becomes a TAB, ``\\a`` a bell, ``\\b`` a backspace), or a
    doubled backslash before a letter (``$\\\\sigma$`` renders as a line break
    and "sigma"): in markdown cells and in displayed Markdown / HTML / LaTeX;
``overlap``
    a figure whose titles overlap (:func:`thesislib.plotting.title_overlaps`
    warns with :class:`~thesislib.plotting.FigureLayoutWarning` when a figure
    is drawn; the lint finds the warning in the cell's output);
``caption``
    an HTML table shown without a ``<caption>``.
"""

from __future__ import annotations

import json
import re
import sys
from dataclasses import dataclass
from pathlib import Path

__all__ = ["MAX_LINES", "RULES", "Problem", "lint_notebook", "lint_paths", "main"]

#: the longest text output a chapter may show (lines)
MAX_LINES = 40

RULES = {
    "twice": "the same output shown twice in a row",
    "long": f"a text output over {MAX_LINES} lines",
    "repr": "a library object's repr left as the cell's value",
    "maths": "a control character or a doubled backslash inside maths",
    "overlap": "a figure whose titles overlap",
    "caption": "a table without a caption",
}

_CONTROL = re.compile(r"[\x00-\x09\x0b-\x1f\x7f]")  # every control character but \n (TAB included)
_DOUBLED = re.compile(r"\\\\[A-Za-z]")
_MATHS = re.compile(r"\$\$.+?\$\$|\$[^$\n]+?\$|```\{math\}.*?```|\\begin\{(\w+\*?)\}.*?\\end\{\1\}", re.S)
_REPR = re.compile(r"^\s*[\[(]*\s*(?:<[\w.]+(?: object)? at 0x[0-9a-f]+>|[A-Z]\w*\()")


@dataclass(frozen=True)
class Problem:
    """One problem: the notebook, the cell's index (0-based, as nbformat counts), the rule, what was seen."""

    notebook: str
    cell: int
    rule: str
    detail: str

    def __str__(self) -> str:
        return f"{self.notebook}, cell {self.cell}: {RULES[self.rule]}: {self.detail}"


def _text(value) -> str:
    return "".join(value) if isinstance(value, list) else str(value)


def _shown(output: dict) -> tuple[str, str]:
    """``(kind, text)`` of what a reader sees of ``output``: the richest of its representations."""
    if output.get("output_type") == "stream":
        return output.get("name", "stdout"), _text(output.get("text", ""))
    if output.get("output_type") == "error":
        return "error", f"{output.get('ename')}: {output.get('evalue')}"
    data = output.get("data", {})
    for kind in ("text/html", "image/png", "image/svg+xml", "text/markdown", "text/latex", "text/plain"):
        if kind in data:
            return kind, _text(data[kind])
    return "other", json.dumps(data, sort_keys=True)


def _short(text: str, n: int = 70) -> str:
    one = " ".join(text.split())
    return one if len(one) <= n else one[: n - 1] + "…"


def _maths_problems(text: str) -> list[str]:
    found = []
    for m in _MATHS.finditer(text):
        block = m.group(0)
        if _CONTROL.search(block):
            c = _CONTROL.search(block).group(0)
            found.append(f"{c!r} in {_short(block)!r}")
        elif _DOUBLED.search(block):
            found.append(f"{_DOUBLED.search(block).group(0)!r} in {_short(block)!r}")
    return found


def lint_notebook(notebook: dict | str | Path, name: str | None = None) -> list[Problem]:
    """The problems of an executed notebook (a path or nbformat's JSON as a dict), in cell order."""
    if not isinstance(notebook, dict):
        name = name or Path(notebook).name
        notebook = json.loads(Path(notebook).read_text(encoding="utf-8"))
    name = name or "notebook"
    problems: list[Problem] = []
    previous: tuple[str, str] | None = None  # the last output of the previous code cell
    for i, cell in enumerate(notebook.get("cells", [])):
        if cell.get("cell_type") == "markdown":
            for what in _maths_problems(_text(cell.get("source", ""))):
                problems.append(Problem(name, i, "maths", what))
            continue
        if cell.get("cell_type") != "code":
            continue
        outputs = cell.get("outputs", [])
        shown = [_shown(o) for o in outputs]
        for j, (kind, text) in enumerate(shown):
            before = shown[j - 1] if j else previous
            if before is not None and (kind, text) == before and text.strip():
                problems.append(Problem(name, i, "twice", f"{kind} {_short(text)!r}"))
            if kind in ("stdout", "stderr", "text/plain"):
                lines = text.rstrip("\n").count("\n") + 1
                if lines > MAX_LINES:
                    problems.append(Problem(name, i, "long", f"{lines} lines, starting {_short(text)!r}"))
            if kind == "stderr" and "FigureLayoutWarning" in text:
                said = next(line for line in text.splitlines() if "FigureLayoutWarning" in line)
                problems.append(Problem(name, i, "overlap", _short(said.split("FigureLayoutWarning:")[-1], 120)))
            if kind == "text/plain" and outputs[j].get("output_type") == "execute_result" and _REPR.match(text):
                problems.append(Problem(name, i, "repr", _short(text)))
            if kind in ("text/html", "text/markdown", "text/latex"):
                for what in _maths_problems(text):
                    problems.append(Problem(name, i, "maths", what))
            if kind == "text/html":
                for table in re.findall(r"<table\b.*?</table>", text, re.S | re.I):
                    if not re.search(r"<caption\b", table, re.I):
                        problems.append(Problem(name, i, "caption", _short(re.sub(r"<[^>]+>", " ", table))))
        previous = shown[-1] if shown else None
    return problems


def lint_paths(paths) -> list[Problem]:
    """The problems of every ``*.ipynb`` under ``paths`` (files or folders), notebook by notebook."""
    files: list[Path] = []
    for p in map(Path, paths):
        files.extend(sorted(p.rglob("*.ipynb")) if p.is_dir() else [p])
    return [problem for f in files if ".ipynb_checkpoints" not in f.parts for problem in lint_notebook(f)]


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        print("usage: python -m thesislib.output_lint NOTEBOOK.ipynb|FOLDER ...", file=sys.stderr)
        return 2
    problems = lint_paths(argv)
    for problem in problems:
        print(problem)
    print(f"{len(problems)} problem(s)" if problems else "no problems", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
