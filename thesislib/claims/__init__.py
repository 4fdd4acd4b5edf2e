"""The closing table of every chapter: thesis claim, thesis number, measured number, verdict.

Each row is computed in the notebook from the run that produced the chapter's
figures; nothing is typed in by hand. A row is one claim (a compound claim of
the thesis becomes several rows), and its verdict comes from one of two
functions, so that every chapter is judged by the same rules (written out on
the book's reproduction page and in :func:`compare`)::

    table = ClaimsTable("ch5_policy_manifold_search")
    table.add("PoMS reaches a higher coverage than MAPE-Iso on the Kicker", "Fig. 5.3",
              compare(poms_cov, iso_cov, ">", names=("PoMS", "MAPE-Iso"), unit=" %"))
    table.add("Our posterior equals gpytorch's", "eq. 2.17",
              exact(err < 1e-6, f"largest difference {err:.0e}"))
    table            # renders as an HTML table in the notebook and the book
    table.save()     # JSON in thesislib.paths.results_dir(), for the reproduction page

A verdict is one of :data:`VERDICTS`. The package has three parts: :mod:`.statistics` (the permutation tests),
:mod:`.verdicts` (the rules: :func:`compare`, :func:`all_of`, :func:`best`,
:func:`similar`, :func:`exact`, :func:`beyond_budget`) and :mod:`.table` (:class:`ClaimsTable`).
"""

from .table import Claim, ClaimsTable
from .verdicts import (
                       ALPHA,
                       VERDICTS,
                       Evidence,
                       all_of,
                       best,
                       beyond_budget,
                       compare,
                       exact,
                       holm,
                       seeds_needed,
                       similar,
)

__all__ = ["VERDICTS", "ALPHA", "Evidence", "Claim", "ClaimsTable", "compare", "holm", "all_of", "best", "similar",
           "exact", "beyond_budget", "seeds_needed"]
