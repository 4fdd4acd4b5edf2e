"""Small result tables for the notebooks: HTML in the book and in JupyterLab, aligned text elsewhere.

    show_table(["method", "error (cm)"], [("informed", "12.3"), ("random", "20.1")],
               caption="after 150 trials")

Cells are shown as given (format numbers before), so the notebook decides the digits.
"""

from __future__ import annotations

import html

__all__ = ["Table", "show_table"]


class Table:
    """A table with a header row, body rows and an optional caption.

    Args:
        header: column titles.
        rows: one sequence of cells per row, as many cells as ``header``.
        caption: a sentence shown above the table.
        numeric: columns to right-align (default: every column whose cells all look like numbers).
    """

    def __init__(self, header, rows, caption: str = "", numeric=None):
        self.header = [str(h) for h in header]
        self.rows = [[str(c) for c in row] for row in rows]
        for i, row in enumerate(self.rows):
            if len(row) != len(self.header):
                raise ValueError(f"rows[{i}] has {len(row)} cells; the header has {len(self.header)}")
        self.caption = str(caption)
        if numeric is None:
            numeric = [j for j in range(len(self.header)) if self.rows and all(_looks_numeric(r[j]) for r in self.rows)]
        self.numeric = set(numeric)

    def _repr_html_(self) -> str:
        def cell(tag, j, text):
            cls = ' class="num"' if j in self.numeric else ""
            return f"<{tag}{cls}>{html.escape(text)}</{tag}>"

        head = "".join(cell("th", j, h) for j, h in enumerate(self.header))
        body = "".join("<tr>" + "".join(cell("td", j, c) for j, c in enumerate(r)) + "</tr>" for r in self.rows)
        cap = f"<caption>{html.escape(self.caption)}</caption>" if self.caption else ""
        return f'<table class="result-table">{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'

    def __repr__(self) -> str:
        widths = [max(len(x) for x in col) for col in zip(self.header, *self.rows)]
        fmt = lambda r: "  ".join(  # noqa: E731
            (c.rjust(w) if j in self.numeric else c.ljust(w)) for j, (c, w) in enumerate(zip(r, widths)))
        lines = ([self.caption] if self.caption else []) + [fmt(self.header), "  ".join("-" * w for w in widths)]
        return "\n".join(lines + [fmt(r) for r in self.rows])


def _looks_numeric(text: str) -> bool:
    t = text.replace(",", "").replace("%", "").replace("±", " ").replace("−", "-").replace("x", "").strip()
    if not t:
        return False
    try:
        [float(part) for part in t.split()]
    except ValueError:
        return False
    return True


def show_table(header, rows, caption: str = "", numeric=None) -> None:
    """Display a :class:`Table` (in a notebook; its text outside one). Returns nothing, so a cell that
    ends with it shows the table once (use :class:`Table` itself to keep one)."""
    table = Table(header, rows, caption, numeric)
    try:
        from IPython.display import display

        display(table)
    except ImportError:  # pragma: no cover - outside IPython
        print(repr(table))
