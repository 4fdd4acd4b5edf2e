"""The output lint finds each kind of problem it names, and nothing in clean outputs."""

from __future__ import annotations

import warnings

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from thesislib import output_lint  # noqa: E402
from thesislib.plotting import FigureLayoutWarning, apply_style, figure, title_overlaps  # noqa: E402


def _nb(*cells):
    return {"cells": list(cells), "metadata": {}, "nbformat": 4, "nbformat_minor": 5}


def _code(*outputs):
    return {"cell_type": "code", "source": "x", "outputs": list(outputs)}


def _md(text):
    return {"cell_type": "markdown", "source": text}


def _result(plain, html=None):
    data = {"text/plain": plain}
    if html is not None:
        data["text/html"] = html
    return {"output_type": "execute_result", "data": data, "metadata": {}}


def _display(html):
    return {"output_type": "display_data", "data": {"text/html": html, "text/plain": "<Table>"}, "metadata": {}}


def _stream(text, name="stdout"):
    return {"output_type": "stream", "name": name, "text": text}


TABLE = "<table><caption>Final coverage</caption><tr><td>1</td></tr></table>"


def _rules(nb):
    return [p.rule for p in output_lint.lint_notebook(nb)]


def test_clean_outputs_have_no_problem():
    nb = _nb(_md("The posterior $\\mu(x) = k_*^\\top K^{-1} y$ and $$\\Sigma_\\theta = \\sigma I \\\\ x$$"),
             _code(_display(TABLE), _stream("3 trials, 2 moved the puck\n")),
             _code(_result("(0.5, 0.25)")), _code(_stream("\n".join(["line"] * output_lint.MAX_LINES))))
    assert output_lint.lint_notebook(nb) == []


def test_a_table_shown_twice_in_a_row():
    assert _rules(_nb(_code(_display(TABLE), _result("<Table>", TABLE)))) == ["twice"]
    assert _rules(_nb(_code(_display(TABLE)), _code(_display(TABLE)))) == ["twice"]  # across adjacent cells


def test_a_long_text_output():
    assert _rules(_nb(_code(_stream("\n".join(["x"] * (output_lint.MAX_LINES + 1)))))) == ["long"]


@pytest.mark.parametrize("plain", ["[TrialRecord(trial=1, index=2603)]", "Evaluation(cell=3)",
                                   "[<matplotlib.lines.Line2D at 0x7f00aa>]", "<thesislib.qd.Archive object at 0x7f0>"])
def test_a_library_repr_left_as_the_cells_value(plain):
    assert _rules(_nb(_code(_result(plain)))) == ["repr"]


@pytest.mark.parametrize("maths", ["$\\Sigma_\theta$", "$$\\alpha\x07lpha$$", "$\\\\sigma$"])
def test_broken_maths(maths):
    assert _rules(_nb(_md(f"Text {maths} more."))) == ["maths"]
    assert _rules(_nb(_code({"output_type": "display_data", "data": {"text/markdown": maths}}))) == ["maths"]


def test_a_table_without_a_caption():
    assert _rules(_nb(_code(_display("<table><tr><td>1</td></tr></table>")))) == ["caption"]


def test_overlapping_titles_warn_when_drawn_and_the_lint_reports_the_warning(tmp_path):
    apply_style()
    fig, axes = figure(1, 3)
    for ax, title in zip(axes[0], ("Rational quadratic (alpha = 500) covariance", "Periodic (p = 0.1) covariance",
                                   "SE")):
        ax.set_title(title)
        ax.imshow([[1, 2], [3, 4]])
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        fig.savefig(tmp_path / "a.png")
    said = [str(w.message) for w in seen if issubclass(w.category, FigureLayoutWarning)]
    assert said and "Rational quadratic" in said[0]
    fine, axes = figure(1, 2)
    for ax in axes[0]:
        ax.set_title("short")
    fine.savefig(tmp_path / "b.png")
    assert title_overlaps(fine) == []
    plt.close("all")
    stderr = _stream(f"/x/plotting.py:1: FigureLayoutWarning: {said[0]}\n", "stderr")
    assert _rules(_nb(_code(stderr))) == ["overlap"]


def test_the_command_line_exits_1_on_a_problem(tmp_path, capsys):
    import json

    bad = tmp_path / "bad.ipynb"
    bad.write_text(json.dumps(_nb(_code(_result("Evaluation(cell=3)")))), encoding="utf-8")
    good = tmp_path / "good.ipynb"
    good.write_text(json.dumps(_nb(_code(_display(TABLE)))), encoding="utf-8")
    assert output_lint.main([str(good)]) == 0
    assert output_lint.main([str(tmp_path)]) == 1
    assert "bad.ipynb, cell 0: a library object's repr left as the cell's value" in capsys.readouterr().out
