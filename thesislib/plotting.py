"""One visual style for every figure in the book.

Call :func:`apply_style` once at the top of a notebook; use :func:`color` so a
method or kernel has the same colour in every chapter. After :func:`apply_style`
every pyplot figure checks its own layout when it is drawn: titles or axis
labels that overlap give a :class:`FigureLayoutWarning` (:func:`title_overlaps`),
which the book's output lint (:mod:`thesislib.output_lint`) turns into a failed
build.
"""

from __future__ import annotations

import itertools
import warnings

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np

__all__ = ["PALETTE", "EXTENDED", "COLUMN_WIDTH", "MIN_FONT_PT", "apply_style", "color", "linestyle", "figure",
           "plot_posterior", "draw_to_array", "failed_cmap", "FigureLayoutWarning", "title_overlaps", "watch_layout",
           "live_sliders"]

#: Colour-blind-safe palette (Okabe & Ito 2008), in the order colours are handed out.
PALETTE = ("#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#F0E442", "#000000")
#: Eleven colours that stay apart on white, for figures with seven or more methods: Okabe & Ito
#: without its yellow, then darker hues from Tol's "muted" scheme.
EXTENDED = ("#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#000000", "#332288", "#999933",
            "#882255", "#888888")
#: Width (inches) of the book's text column: figures are drawn at most this wide, so that a
#: font of ``MIN_FONT_PT`` points is shown at that size (the HTML column is about 690 px).
COLUMN_WIDTH = 7.0
MIN_FONT_PT = 9

_FIXED = {
    # kernels (chapter 2)
    "se": PALETTE[0],
    "matern12": PALETTE[5],
    "matern32": PALETTE[3],
    "matern52": PALETTE[2],
    "rq": PALETTE[1],
    "periodic": PALETTE[4],
    # search methods (chapters 3 and 5)
    "informed": PALETTE[0],
    "random": PALETTE[7],
    "uidf": PALETTE[1],
    "entropy": PALETTE[5],
    "bo": PALETTE[3],
    # chapter 5's methods: seven (and the Glorot baseline) told apart by colour, the
    # random-search baselines also by a dashed line (see linestyle)
    "poms": EXTENDED[0],
    "poms-pinv": EXTENDED[8],  # olive: the sky blue EXTENDED[5] was hard to tell from PoMS's blue
    "mape-iso": EXTENDED[1],
    "mape-isolinedd": EXTENDED[2],
    "dde": EXTENDED[3],
    "poms-pca": EXTENDED[4],
    "poms-no-jacobian": EXTENDED[7],
    "ps-uniform": EXTENDED[6],
    "ps-glorot": EXTENDED[10],
    # chapter 5's mixing strategies (region-based is PoMS' default)
    "region": EXTENDED[0],
    "none": EXTENDED[6],
    "fixed": EXTENDED[1],
    "ucb": EXTENDED[2],
    "improvement": EXTENDED[3],
    # chapter 4's add conditions ("random" keeps the random-search black)
    "fitness": EXTENDED[0],
    "timing-first": EXTENDED[1],
    "timing-last": EXTENDED[2],
    "neighbour-similar": EXTENDED[4],
    "neighbour-different": EXTENDED[3],
    "hybrid": EXTENDED[5],
}
_DASHED = {"ps-uniform", "ps-glorot", "random", "none"}
_assigned: dict[str, str] = {}


def color(name: str) -> str:
    """The colour of ``name`` (kernel or method); unknown names get the next free colour."""
    key = str(name).lower()
    if key in _FIXED:
        return _FIXED[key]
    if key not in _assigned:
        used = set(_FIXED.values()) if len(_assigned) < 4 else set()
        free = [c for c in EXTENDED if c not in used and c not in _assigned.values()] or list(EXTENDED)
        _assigned[key] = free[0]
    return _assigned[key]


def linestyle(name: str) -> str:
    """``"--"`` for the random-search baselines, ``"-"`` otherwise (a second cue beside colour)."""
    return "--" if str(name).lower() in _DASHED else "-"


def failed_cmap(name: str = "viridis", failed: str = "#d9d9d9"):
    """``name`` with NaN cells (failed or empty) drawn in a light grey, outside the colour scale."""
    cmap = mpl.colormaps[name].copy()
    cmap.set_bad(failed)
    return cmap


def apply_style() -> None:
    """Set the book's matplotlib defaults: figures as wide as the HTML column (about 690 px), no
    text below :data:`MIN_FONT_PT` points at the size shown, and in a notebook PNGs at twice that
    resolution (shown at the same size)."""
    mpl.rcParams.update(
        {
            "figure.dpi": 130,
            "savefig.dpi": 130,
            "figure.figsize": (COLUMN_WIDTH, 3.6),
            "figure.constrained_layout.use": True,
            "axes.prop_cycle": mpl.cycler(color=list(PALETTE)),
            "axes.spines.top": False,
            "axes.spines.right": False,
            "axes.grid": True,
            "grid.alpha": 0.25,
            "font.size": MIN_FONT_PT,
            "axes.titlesize": MIN_FONT_PT + 1,
            "axes.labelsize": MIN_FONT_PT,
            "xtick.labelsize": MIN_FONT_PT,
            "ytick.labelsize": MIN_FONT_PT,
            "legend.fontsize": MIN_FONT_PT,
            "figure.titlesize": MIN_FONT_PT + 1,
            "legend.title_fontsize": MIN_FONT_PT,
            "legend.frameon": False,
            "image.cmap": "viridis",
            "lines.linewidth": 1.5,
            "figure.hooks": ["thesislib.plotting:watch_layout"],
        }
    )
    _retina()


def _retina() -> None:
    """In a notebook, figures are shown as PNGs at twice their pixel size, at the same size on the page
    (sharp on high-density screens and when opened full size; issue 23). Nothing outside IPython."""
    try:
        from IPython import get_ipython
        from matplotlib_inline.backend_inline import set_matplotlib_formats
    except ImportError:
        return
    if get_ipython() is not None:
        set_matplotlib_formats("retina")


class FigureLayoutWarning(UserWarning):
    """A figure was drawn with overlapping titles or axis labels (see :func:`title_overlaps`)."""


def _labels(fig) -> list[tuple[str, object]]:
    """``(name, Text)`` of every visible, non-empty title and axis label of ``fig`` (subfigures included)."""
    found = []
    for name in ("_suptitle", "_supxlabel", "_supylabel"):
        text = getattr(fig, name, None)
        if text is not None:
            found.append(("figure", text))
    for sub in getattr(fig, "subfigs", []):
        found.extend(_labels(sub))
    for ax in fig.axes:
        for text in (ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label):
            found.append((ax, text))
    return [(owner, t) for owner, t in found if t.get_visible() and t.get_text().strip()]


def title_overlaps(fig, renderer=None) -> list[tuple[str, str]]:
    """Pairs of texts of ``fig`` (axes titles, axis labels, the figure's titles) of different axes whose boxes
    overlap once drawn, as ``(text, text)``; empty when the layout is clean."""
    renderer = renderer or fig.canvas.get_renderer()
    boxes = [(owner, t.get_text(), t.get_window_extent(renderer)) for owner, t in _labels(fig)]
    out = []
    for (o1, s1, b1), (o2, s2, b2) in itertools.combinations(boxes, 2):
        if o1 is not o2 and b1.width > 0 and b2.width > 0 and b1.overlaps(b2):
            inter = min(b1.x1, b2.x1) - max(b1.x0, b2.x0), min(b1.y1, b2.y1) - max(b1.y0, b2.y0)
            if inter[0] > 1 and inter[1] > 1:  # more than a pixel each way: touching is not overlapping
                out.append((s1, s2))
    return out


def _check_layout(event) -> None:
    fig = event.canvas.figure
    said = fig.__dict__.setdefault("_thesislib_layout_said", set())
    for a, b in title_overlaps(fig, event.renderer):
        if (a, b) not in said:
            said.add((a, b))
            warnings.warn(f"in a figure, {a!r} overlaps {b!r}", FigureLayoutWarning, stacklevel=2)


def watch_layout(fig) -> None:
    """Make ``fig`` check :func:`title_overlaps` each time it is drawn (``figure.hooks``, set by
    :func:`apply_style`)."""
    fig.canvas.mpl_connect("draw_event", _check_layout)


def figure(nrows: int = 1, ncols: int = 1, width: float = COLUMN_WIDTH, height: float | None = None, **kwargs):
    """``plt.subplots`` with the book's sizes: ``height`` defaults to a row height of 2.6 in.

    A figure asked for wider than the column (:data:`COLUMN_WIDTH`) is drawn at the column's
    width (its height shrinks by the square root of the same factor), so that its fonts are
    shown at their size instead of being scaled down with the picture.
    """
    if height is None:
        height = 2.6 * nrows + 0.4
    if width > COLUMN_WIDTH:
        factor = COLUMN_WIDTH / width
        width, height = COLUMN_WIDTH, height * factor**0.5
    return plt.subplots(nrows, ncols, figsize=(width, height), squeeze=False, **kwargs)


def plot_posterior(ax, x, posterior, X=None, y=None, truth=None, samples=None, label: str = "posterior mean", c=None):
    """Draw a 1-D GP posterior on ``ax``: mean, a +-2 std band, optional data, truth and samples.

    Args:
        x: ``(m,)`` test inputs, sorted.
        posterior: a :class:`thesislib.gp.Posterior` at ``x``.
        X, y: ``(n,)`` training inputs and targets to mark.
        truth: ``(m,)`` the true function at ``x``.
        samples: ``(k, m)`` posterior sample paths.
    """
    c = c or PALETTE[0]
    x = np.asarray(x).reshape(-1)
    std = posterior.std
    ax.fill_between(x, posterior.mean - 2 * std, posterior.mean + 2 * std, color=c, alpha=0.18, lw=0,
                    label="mean ± 2 std")
    if samples is not None:
        for s in np.atleast_2d(samples):
            ax.plot(x, s, color=c, lw=0.6, alpha=0.5)
    if truth is not None:
        ax.plot(x, truth, color="0.35", ls="--", lw=1.0, label="true function")
    ax.plot(x, posterior.mean, color=c, label=label)
    if X is not None and y is not None:
        ax.plot(np.asarray(X).reshape(-1), np.asarray(y).reshape(-1), "o", color="k", ms=4, label="observations")
    return ax


def draw_to_array(draw, width: int, height: int) -> np.ndarray:
    """Call ``draw(ax)`` on a full-bleed axis of a ``width`` x ``height`` pixel figure and return
    the picture as an ``(height, width, 3)`` uint8 array (no display needed)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width / 100, height / 100), dpi=100, layout="none")
    canvas = FigureCanvasAgg(fig)
    draw(fig.add_axes((0, 0, 1, 1)))
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


class FrameSlider:
    """Precomputed frames behind sliders that work in the static HTML book (no kernel, no network).

    ``draw(*values)`` draws one frame (a matplotlib figure, closed after rendering) for one value
    of each parameter; every combination is rendered once, as a PNG embedded in the page, and a
    few lines of inline JavaScript swap the picture when a slider moves. In a live notebook the
    same output shows the frames (trusted notebooks run the script; the chapters keep ipywidgets
    for live exploration as well).

    Args:
        draw: ``draw(v1, v2, ...) -> Figure``.
        params: ``{label: [values...]}``, one slider per entry, in order.
        alt: the alternative text of the picture (``{label}`` fields are filled in per frame).
        initial: ``{label: value}`` to show first (default: each parameter's first value).
        dpi: resolution of the frames (they are shown at the column's width).
        fmt: how a value is printed beside its slider.
    """

    def __init__(self, draw, params: dict, alt: str, initial: dict | None = None, dpi: int = 90, fmt: str = "{}"):
        import base64
        import hashlib
        import io
        import itertools

        if not params:
            raise ValueError("params must name at least one slider: {label: [values, ...]}")
        self.labels = list(params)
        self.values = [list(v) for v in params.values()]
        if any(len(v) == 0 for v in self.values):
            raise ValueError("every slider in params needs at least one value")
        self.fmt = fmt
        self.frames, self.alts = [], []
        for combo in itertools.product(*self.values):
            fig = draw(*combo)
            buf = io.BytesIO()
            fig.savefig(buf, format="png", dpi=dpi)
            plt.close(fig)
            self.frames.append(base64.b64encode(buf.getvalue()).decode("ascii"))
            self.alts.append(alt.format(**dict(zip(self.labels, combo))))
        initial = initial or {}
        self.start = [v.index(initial[k]) if k in initial else 0 for k, v in zip(self.labels, self.values)]
        self.id = "fs-" + hashlib.sha1("".join(self.frames).encode()).hexdigest()[:10]

    @property
    def nbytes(self) -> int:
        """Bytes of all the frames' PNG data (base64)."""
        return sum(len(f) for f in self.frames)

    def _index(self, positions) -> int:
        i = 0
        for pos, vals in zip(positions, self.values):
            i = i * len(vals) + pos
        return i

    def _repr_html_(self) -> str:
        import html as _html
        import json as _json

        start = self._index(self.start)
        sliders = []
        for k, (label, vals) in enumerate(zip(self.labels, self.values)):
            shown = [self.fmt.format(v) for v in vals]
            sliders.append(
                f'<label class="frame-slider-control">{_html.escape(label)} '
                f'<input type="range" min="0" max="{len(vals) - 1}" step="1" value="{self.start[k]}" '
                f'data-k="{k}" aria-label="{_html.escape(label)}"> '
                f'<output>{_html.escape(shown[self.start[k]])}</output></label>'
            )
        shown_all = [[self.fmt.format(v) for v in vals] for vals in self.values]
        sizes = [len(v) for v in self.values]
        script = (
            "(function(){var root=document.getElementById(%s);if(!root)return;"
            "var frames=%s,alts=%s,names=%s,sizes=%s,img=root.querySelector('img'),"
            "inputs=root.querySelectorAll('input[type=range]');"
            "function show(){var i=0;inputs.forEach(function(s,k){i=i*sizes[k]+parseInt(s.value,10);"
            "s.parentNode.querySelector('output').textContent=names[k][parseInt(s.value,10)];});"
            "img.src='data:image/png;base64,'+frames[i];img.alt=alts[i];img.dataset.frame=i;}"
            "inputs.forEach(function(s){s.addEventListener('input',show);});})();"
        ) % (_json.dumps(self.id), _json.dumps(self.frames), _json.dumps(self.alts), _json.dumps(shown_all),
             _json.dumps(sizes))
        return (
            f'<div class="frame-slider" id="{self.id}">'
            f'<img src="data:image/png;base64,{self.frames[start]}" alt="{_html.escape(self.alts[start])}" '
            f'data-frame="{start}">'
            f'<div class="frame-slider-controls">{"".join(sliders)}</div>'
            f"<script>{script}</script></div>"
        )


def live_sliders(function, **controls):
    """ipywidgets controls for ``function`` (``ipywidgets.interactive``'s arguments) that draw nothing
    until they are used: a "Draw" button draws with the shown values, and after that every change
    redraws, as ``interactive`` does.

    Why not ``interactive`` itself: it calls ``function`` inside its Output widget as soon as it is
    displayed, and a notebook executed without a browser (the book build, nbmake) can then wait forever
    for the cell to finish (nbclient's handling of an Output widget's messages; jupyter/nbclient#312,
    jupyter/nbconvert#2029). Drawing nothing until a control is used sends no such message while a
    notebook is executed; in a live notebook it costs one click.
    """
    import ipywidgets as widgets  # optional for the library (environment.txt has it)

    box = widgets.interactive(function, {"manual": True, "manual_name": "Draw"}, **controls)
    for control in box.kwargs_widgets:
        control.observe(box.update, names="value")
    return box
