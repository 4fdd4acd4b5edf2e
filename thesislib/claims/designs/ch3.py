"""The designs of the ch3 claims rows (see :mod:`thesislib.claims.designs`).

Notebook ``notebooks/ch3_informed_search.md`` (chapter id ``ch3_informed_search``), one design per row, in
the table's order. Its sizes per scale come from :func:`thesislib.informed.experiment.budget`
(smoke / book / full): ``seeds_small`` 2 / 10 / 20 seeds of the 10×10 study (30 / 70 / 70 trials),
``seeds_2link`` 1 / 3 / 5 seeds of the 2-link study (30 / 150 / 150 trials), ``seeds_5link`` 1 / 3 / 5
seeds of the 5-link study (12 / 300 / 300 trials); the 5-link sensitivity study runs one seed for each
of 2 / 4 / 4 kernel settings (``sweep`` off at smoke scale).
"""

from .base import Design

_SMALL = {"smoke": 2, "book": 10, "full": 20}  # budget().seeds_small
_TWO_LINK = {"smoke": 1, "book": 3, "full": 5}  # budget().seeds_2link
_FIVE_LINK = {"smoke": 1, "book": 3, "full": 5}  # budget().seeds_5link
_SETTINGS = {"smoke": 2, "book": 4, "full": 4}  # kernel settings of the 5-link sensitivity study
#: repeated timings of the rank-one update and of the refactorisation (pairs), at every scale
N_TIMINGS = 10

DESIGNS: tuple[Design, ...] = (
    Design(
        "ch3.10x10-successes",
        "10×10 grid: informed search finds more successful trials than random",
        "§3.4.1.1, Fig. 3.5: 16 vs 11 successful trials after 50",
        "unpaired",
        expect=">",
        units={"": _SMALL},
        at_convergence=True,
        note="Successful trials after 50 per seed, informed against random, unpaired, as the notebook has "
             "compared them (a seed number is not a shared initial state). A claim at trial 50: not at this "
             "scale below it (smoke scale runs 30 trials). 2 seeds a side at smoke scale cannot reach 0.05 "
             "(1/6): undecidable there.",
    ),
    Design(
        "ch3.10x10-whole-region",
        "10×10 grid: by trial 70 informed search has sampled the whole useful region",
        "§3.4.1.1",
        "constant",
        expect="<",
        units={"": _SMALL},
        at_convergence=True,
        note="Useful movements not yet found by trial 70, per seed, against 0.5 (none missing). A claim at "
             "trial 70: not at this scale below it.",
    ),
    Design(
        "ch3.10x10-random-less",
        "10×10 grid: by trial 70 random search has found less of the useful region than informed",
        "§3.4.1.1 (random needs at least 6 more samples)",
        "unpaired",
        expect=">",
        units={"": _SMALL},
        at_convergence=True,
        note="Share of the useful region found by trial 70 per seed, informed against random, unpaired. A "
             "claim at trial 70, like the row before it (which already said so with its budget): not at "
             "this scale below it.",
    ),
    Design(
        "ch3.2link-error",
        "2-link: informed search has a lower mean test error than random",
        "Figs. 3.6–3.7 (best: RQ, σl² = 0.01, cov = 5)",
        "unpaired",
        expect="<",
        units={"": _TWO_LINK},
        note="Mean test error on the 140 targets after the last trial, per seed, unpaired. 3 seeds a side "
             "at book scale reach exactly 0.05 (1/20) only by complete separation; 1 at smoke scale cannot "
             "(undecidable).",
    ),
    Design(
        "ch3.2link-failed",
        "2-link: informed search has fewer failed test cases than random",
        "Figs. 3.6–3.7",
        "unpaired",
        expect="<",
        units={"": _TWO_LINK},
        note="Failed test cases of 140 after the last trial, per seed, unpaired; seeds as the row before.",
    ),
    Design(
        "ch3.rank-one-update",
        "Exact GP inference over the whole grid after every trial is affordable",
        "§3.3.2.1: seconds per inference on a GTX 1070",
        "paired",
        expect=">",
        units={"": {"smoke": N_TIMINGS, "book": N_TIMINGS, "full": N_TIMINGS}},
        note="A self-check of this book, not tallied: the thesis' number is seconds on a GPU this book does "
             "not have, and what the row measures is wall-clock time on the build's machine, which no exact "
             "check can judge (it was exact(ratio > 5) on one best-of-3 timing). Now 10 timings of the full "
             "refactorisation against 10 of the rank-one update, paired by call (taken back to back, under the "
             "same load), refactorising slower: 1/2^10.",
    ),
    Design(
        "ch3.5link-first-useful",
        "5-link: informed search has a partly useful model within 5 trials",
        "Fig. 3.8: fewer than 5",
        "constant",
        expect="<",
        units={"": _FIVE_LINK},
        note="First partly useful trial per seed (∞: never) against 5. 3 seeds at book scale cannot reach "
             "0.05 (1/8): undecidable there; 5 at full scale can (1/32).",
    ),
    Design(
        "ch3.5link-random-later",
        "5-link: random search needs more trials than informed before a partly useful model (about 40)",
        "Fig. 3.8: ~40 vs < 5",
        "unpaired",
        expect=">",
        units={"": _FIVE_LINK},
        note="First partly useful trial per seed, random against informed, unpaired (∞ ties with ∞).",
    ),
    Design(
        "ch3.5link-keeps-improving",
        "5-link: informed search keeps improving after trial 100",
        "Fig. 3.8 (up to trial 300)",
        "constant",
        expect=">",
        units={"": _FIVE_LINK},
        at_convergence=True,
        note="Error drop from trial 100 to the last trial per seed, against 0. A claim up to trial 300: not at "
             "this scale below it. 3 seeds at book scale cannot reach 0.05 (1/8): undecidable there.",
    ),
    Design(
        "ch3.5link-random-stagnates",
        "5-link: random search stagnates after trial 100 (improves less than informed)",
        "Fig. 3.8",
        "unpaired",
        expect="<",
        units={"": _FIVE_LINK},
        at_convergence=True,
        note="Error drop from trial 100 to the last trial per seed, random against informed, unpaired; a "
             "claim up to trial 300, as the row before.",
    ),
    Design(
        "ch3.5link-final-error",
        "5-link: informed search ends with a lower test error than random",
        "Fig. 3.8",
        "unpaired",
        expect="<",
        units={"": _FIVE_LINK},
        note="Mean test error after the last trial per seed, unpaired.",
    ),
    Design(
        "ch3.5link-uidf-sensitive",
        "5-link: UIDF-only is more sensitive to its hyper-parameters than informed search and BO",
        "§3.4.1.2, Fig. 3.8 (UIDF-only unstable)",
        "unpaired",
        expect=">",
        rivals=("informed", "bo"),
        units={"": 1},
        note="One spread (max − min of the final error over the kernel settings, one seed each) per method, "
             "UIDF against each rival: 1 against 1 cannot reach 0.05 (1/2) at any scale, undecidable by "
             "design; seeds of the sweep would decide it.",
    ),
    Design(
        "ch3.5link-bo-consistent",
        "5-link: the BO variant is more consistent across settings than UIDF-only",
        "Fig. 3.8 (Englert et al. 2016 adaptation)",
        "unpaired",
        expect="<",
        units={"": 1},
        note="One spread per method, as the row before: undecidable by design at every scale.",
    ),
    Design(
        "ch3.5link-bo-unreachable",
        "5-link: the BO variant leaves more test targets unreachable than informed search",
        "Fig. 3.8",
        "paired",
        expect=">",
        units={"": _SETTINGS},
        note="Failed test cases after the last trial, paired by kernel setting (one seed each): 2 / 4 / 4 "
             "settings reach 1/4, 1/16, 1/16, never 0.05: undecidable at every scale.",
    ),
    Design(
        "ch3.entropy-uidf",
        "Entropy search is the UIDF in disguise (same ranking of every movement)",
        "§3.4.1.2: entropy ∝ log variance",
        "exact",
        note="A deterministic computation: the entropy ½ log(2πe σ²) is a monotone function of the variance, "
             "so their rank correlation over the grid is 1 up to round-off, whatever state the (seeded) run "
             "is in.",
    ),
    Design(
        "ch3.transfer",
        "Transfer: re-running only the successful trials beats the untransferred model",
        "§3.3.4, Table 3.1 (robot): 43.73 vs 66.18 cm with 24 trials",
        "paired",
        expect="<",
        units={"": 4},
        note="Mean test error after the transfer against the untransferred model, paired by puck change, "
             "for each of the 4 changes the notebook makes (damping ×5, ×10, mass ×0.5, friction ×0.3). Before, "
             "only the changes that moved the puck by more than 2 cm counted, a number of pairs known only "
             "after the runs; a change that barely moves the puck gives a near-tie, the smallest signed rank. "
             "4 pairs cannot reach 0.05 (1/16): undecidable at every scale.",
    ),
)
