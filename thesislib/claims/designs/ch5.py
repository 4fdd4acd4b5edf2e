"""The designs of the ch5 claims rows (see :mod:`thesislib.claims.designs`)."""

from . import Design

DESIGNS: tuple[Design, ...] = ()
