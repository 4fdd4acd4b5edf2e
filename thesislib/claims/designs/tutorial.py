"""The designs of the tutorial claims rows (see :mod:`thesislib.claims.designs`).

Notebook ``notebooks/tutorial_your_own_problem.md`` (chapter id ``tutorial_your_own_problem``), one design per
row. Its sizes per scale are the notebook's ``B = scale.pick(...)``: 2 / 5 / 5 seeds per method at smoke /
book / full scale. A reader who changes the seeds declares a design of their own
(``claims.designs.Design(...)``, passed as ``design=``) before the runs.
"""

from .base import Design

DESIGNS: tuple[Design, ...] = (
    Design(
        "tutorial.same-archive",
        "A search gives the same archive wherever its evaluations run",
        "(design: episodes are deterministic; thesis §5.4 ran on a cluster)",
        "exact",
        note="A self-check of the library, deterministic: seed 0 of each method in this process and on a "
             "2-worker pool must give identical archives, elite for elite.",
    ),
    Design(
        "tutorial.A1",
        "PoMS reaches a higher coverage than MAPE-Iso (A1, on a new task)",
        "Fig. 5.3 (the thesis' four tasks, 1e6 evaluations)",
        "unpaired",
        expect=">",
        units={"": {"smoke": 2, "book": 5, "full": 5}},
        note="Final coverage per seed, PoMS against MAPE-Iso, unpaired, as the notebook compares them. 2 "
             "seeds a side at smoke scale cannot reach 0.05 (1/6): undecidable there; 5 at book and full "
             "scale reach 1/252.",
    ),
)
