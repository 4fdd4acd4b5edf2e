"""The designs of the ch3 claims rows (see :mod:`thesislib.claims.designs`)."""

from . import Design

DESIGNS: tuple[Design, ...] = ()
