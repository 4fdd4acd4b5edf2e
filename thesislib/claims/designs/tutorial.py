"""The designs of the tutorial claims rows (see :mod:`thesislib.claims.designs`)."""

from . import Design

DESIGNS: tuple[Design, ...] = ()
