"""Every "Implementation note" admonition of the notebooks has the four parts the
introduction promises, in order, and stays short.

The introduction (book/intro.md) says that each such note gives what the thesis wrote,
what the authors' code did, what this book does, and why. This test reads the MyST
sources only (no notebook is executed): it finds each admonition whose title starts
with "Implementation note", from its opening fence line to the closing fence of the
same length, and checks that its body holds the labels "**The thesis.**",
"**The authors' code.**", "**This book.**" and "**Why.**" in that order, and that the
body (the lines between the fences, without the directive's ``:option:`` lines such as
``:class: note``) has at most ``MAX_WORDS`` whitespace-separated words.
"""

from __future__ import annotations

import re

import pytest

from thesislib.paths import REPO_ROOT

NOTEBOOKS = sorted((REPO_ROOT / "notebooks").glob("*.md"))
LABELS = ("**The thesis.**", "**The authors' code.**", "**This book.**", "**Why.**")
MAX_WORDS = 260

_OPENING = re.compile(r"^(?P<fence>`{3,}|~{3,})\{admonition\}\s*Implementation note\b")


def implementation_notes(text: str) -> list[tuple[int, str, str]]:
    """``(line number, title line, body)`` of every Implementation note admonition in ``text``."""
    lines = text.split("\n")
    notes, i = [], 0
    while i < len(lines):
        opening = _OPENING.match(lines[i].lstrip())
        if not opening:
            i += 1
            continue
        fence = opening.group("fence")
        closing = re.compile(rf"^\s*{re.escape(fence)}\s*$")
        j = i + 1
        while j < len(lines) and not closing.match(lines[j]):
            j += 1
        assert j < len(lines), f"line {i + 1}: the admonition {lines[i]!r} is never closed"
        body = [line for line in lines[i + 1 : j] if not re.match(r"^\s*:[\w-]+:", line)]
        notes.append((i + 1, lines[i], "\n".join(body)))
        i = j + 1
    return notes


NOTES = [(source, *note) for source in NOTEBOOKS for note in implementation_notes(source.read_text(encoding="utf-8"))]


def test_the_notebooks_have_implementation_notes():
    assert NOTEBOOKS, "no notebooks found"
    assert len(NOTES) >= 20, f"expected about 21 implementation notes, found {len(NOTES)}"


@pytest.mark.parametrize(
    "source, line, title, body", NOTES, ids=[f"{s.stem}:{line}" for s, line, _, _ in NOTES]
)
def test_implementation_note_has_the_four_parts_in_order_and_is_short(source, line, title, body):
    where = f"{source.name}:{line} ({title.strip()})"
    positions = [body.find(label) for label in LABELS]
    missing = [label for label, at in zip(LABELS, positions) if at < 0]
    assert not missing, f"{where} lacks {missing}"
    assert positions == sorted(positions), f"{where}: the labels are out of order"
    for label in LABELS:
        assert body.count(label) == 1, f"{where} has {label} more than once"
    words = len(body.split())
    assert words <= MAX_WORDS, f"{where} has {words} words, more than {MAX_WORDS}"
