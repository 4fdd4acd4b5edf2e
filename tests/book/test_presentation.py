"""The book's presentation helpers: result tables, offline frame sliders, figure sizes and colours."""

import base64
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from thesislib import plotting  # noqa: E402
from thesislib.tables import Table  # noqa: E402


def test_table_html_escapes_aligns_numbers_and_checks_row_length():
    t = Table(["method", "error (cm)"], [("a<b>", "12.3"), ("random", "1,020.5")], caption="after 150 trials")
    html = t._repr_html_()
    assert "a&lt;b&gt;" in html and "<caption>after 150 trials</caption>" in html
    assert html.count('class="num"') == 3  # the header and both cells of the numeric column
    text = repr(t).splitlines()
    assert text[0] == "after 150 trials" and text[-1].endswith("1,020.5")
    with pytest.raises(ValueError, match=r"rows\[1\] has 1 cells; the header has 2"):
        Table(["a", "b"], [("1", "2"), ("3",)])


def test_frame_slider_renders_every_combination_in_order():
    plotting.apply_style()
    drawn = []

    def draw(a, b):
        drawn.append((a, b))
        fig, ax = plotting.figure(1, 1, height=1.5)
        ax[0, 0].plot([0, 1], [a, b])
        return fig

    s = plotting.FrameSlider(draw, {"a": [1, 2, 3], "b": [0, 5]}, alt="line from {a} to {b}", initial={"a": 2, "b": 5})
    assert drawn == [(1, 0), (1, 5), (2, 0), (2, 5), (3, 0), (3, 5)]
    assert len(s.frames) == 6 and s.alts[3] == "line from 2 to 5"
    assert all(base64.b64decode(f)[:8] == b"\x89PNG\r\n\x1a\n" for f in s.frames)
    html = s._repr_html_()
    first = re.search(r'<img src="data:image/png;base64,([^"]+)" alt="([^"]+)" data-frame="(\d+)"', html)
    assert first.group(1) == s.frames[3] and first.group(2) == "line from 2 to 5" and first.group(3) == "3"
    assert html.count('type="range"') == 2 and "http" not in html  # nothing fetched from anywhere
    assert s.id == plotting.FrameSlider(draw, {"a": [1, 2, 3], "b": [0, 5]}, alt="x").id  # same frames, same id
    assert plt.get_fignums() == []  # every frame's figure was closed


def test_frame_slider_rejects_empty_parameters():
    with pytest.raises(ValueError, match="params must name at least one slider"):
        plotting.FrameSlider(lambda: None, {}, alt="x")
    with pytest.raises(ValueError, match="at least one value"):
        plotting.FrameSlider(lambda a: None, {"a": []}, alt="x")


def test_figures_are_at_most_the_column_wide_and_fonts_at_least_9_pt():
    plotting.apply_style()
    fig, _ = plotting.figure(2, 4, width=12, height=5.4)
    w, h = fig.get_size_inches()
    assert w == pytest.approx(plotting.COLUMN_WIDTH) and h == pytest.approx(5.4 * (7 / 12) ** 0.5)
    plt.close(fig)
    for key in ("font.size", "xtick.labelsize", "ytick.labelsize", "legend.fontsize", "axes.labelsize"):
        assert float(matplotlib.rcParams[key]) >= plotting.MIN_FONT_PT


def test_chapter5_methods_have_distinct_colours():
    methods = ("poms", "mape-iso", "mape-isolinedd", "dde", "poms-pca", "poms-no-jacobian", "ps-uniform", "ps-glorot")
    assert len({plotting.color(m) for m in methods}) == len(methods)
    conditions = ("fitness", "random", "timing-first", "timing-last", "neighbour-similar", "neighbour-different",
                  "hybrid")
    assert len({plotting.color(c) for c in conditions}) == len(conditions)
    assert plotting.linestyle("ps-uniform") == "--" and plotting.linestyle("poms") == "-"


def test_no_chapter_shows_more_than_half_its_code_cells():
    """A chapter reads as text with its method's code (issue 43): cells that only import, build tables,
    claims rows or glue are collapsed (``hide-input``), so at most half of a chapter's code cells show."""
    import jupytext

    from thesislib.paths import REPO_ROOT

    hidden = {"hide-input", "remove-input", "remove-cell", "hide-cell"}
    for path in sorted((REPO_ROOT / "notebooks").glob("ch*.md")):
        code = [c for c in jupytext.read(path).cells if c.cell_type == "code"]
        shown = [c for c in code if not hidden & set(c.metadata.get("tags", []))]
        assert 2 * len(shown) <= len(code), f"{path.name} shows {len(shown)} of its {len(code)} code cells"
        loud = [c.source.splitlines()[0] for c in shown if "show_table(" in c.source or "table.add(" in c.source
                and "figure(" not in c.source]
        assert not loud, f"{path.name} shows cells that only build tables or claims rows: {loud[:3]}"
