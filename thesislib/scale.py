"""Experiment scales: ``smoke``, ``book`` and ``full``.

Every experiment in the book exists in three sizes, chosen by the environment
variable ``THESISLIB_SCALE``:

``smoke``
    seconds per notebook; what the test suite and CI run.
``book``
    the default; what the book build runs (the whole book in at most 45
    minutes on a 2-core machine).
``full``
    the thesis' own budgets, for the command line and clusters.

The module uses only the standard library so that ``python -m thesislib.scale``
can check the variable before anything else is installed::

    $ THESISLIB_SCALE=bogus python -m thesislib.scale
    thesislib: THESISLIB_SCALE='bogus' is not a scale; allowed values: smoke, book, full
"""

from __future__ import annotations

import os
import sys
from typing import TypeVar

ENV_VAR = "THESISLIB_SCALE"
SCALES = ("smoke", "book", "full")
DEFAULT = "book"

T = TypeVar("T")


class ScaleError(ValueError):
    """An unknown scale name."""


def validate(name: str, field: str = "scale") -> str:
    """Return ``name`` normalised (stripped, lower case) if it is a scale.

    Raises:
        ScaleError: naming ``field`` and the allowed values.
    """
    if not isinstance(name, str):
        raise ScaleError(f"{field} must be a string, one of {', '.join(SCALES)}; got {name!r}")
    normalised = name.strip().lower()
    if normalised not in SCALES:
        raise ScaleError(f"{field}={name!r} is not a scale; allowed values: {', '.join(SCALES)}")
    return normalised


def current() -> str:
    """The scale selected by ``THESISLIB_SCALE`` (``book`` when unset or empty)."""
    raw = os.environ.get(ENV_VAR, "")
    if raw.strip() == "":
        return DEFAULT
    return validate(raw, field=ENV_VAR)


def pick(*, smoke: T, book: T, full: T, scale: str | None = None) -> T:
    """The value that belongs to ``scale`` (default: :func:`current`).

    Example:
        >>> pick(smoke=50, book=1000, full=1000, scale="smoke")
        50
    """
    chosen = current() if scale is None else validate(scale)
    return {"smoke": smoke, "book": book, "full": full}[chosen]


def main(argv: list[str] | None = None) -> int:
    """Print the current scale, or a clear error and exit status 2."""
    del argv
    try:
        print(current())
    except ScaleError as err:
        print(f"thesislib: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
