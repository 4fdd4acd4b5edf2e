"""The designs of chapter 5's claims rows (chapter 5's notebook; see :mod:`thesislib.claims.designs`).

Variants name where a row's runs come from: ``core`` (the core comparison this build runs: the Kicker
and the 2D-Striker at smoke and book scale, every task at full), ``core-unpaired`` (the same, read from
``THESISLIB_RUNS`` runs that do not share initial populations), ``pairs`` (PoMS and MAPE-Iso on the other
tasks, one seed), ``small`` (the one-seed studies), and the committed files under ``book/precomputed/`` by
name (``kicker-5x``: 5 seeds of the core methods on the Kicker at 100,500 evaluations, paired by seed;
``thesis-kicker``: the thesis' budget, declared before its runs).

The thesis' rivals: its state-of-the-art methods are MAPE-Iso, MAPE-IsoLineDD and DDE (§5.4.3); PoMS-pinv is
the book's own variant and never a rival of a thesis claim. The notebook judges the core comparison's methods
(PoMS, PoMS-pinv, DDE, MAPE-Iso) at every scale, so MAPE-Iso and DDE of them: at full scale MAPE-IsoLineDD runs
too, but only the all-methods figure shows it (a known gap, said in the rows' "not in this comparison").
"""

from __future__ import annotations

from .base import Design

_CORE = {"smoke": 2, "book": 5, "full": 5}
#: committed files: kicker-5x (issue 35: 5 seeds at 100,500 evaluations); thesis-kicker (issue 41, declared before
#: its runs: PoMS, MAPE-Iso and DDE, 5 seeds each, at least 1,002,000 evaluations per run, paired by seed)
_FILES = {"kicker-5x": 5, "thesis-kicker": 5}
_CORE_UNITS = {"core": _CORE, "core-unpaired": _CORE, **_FILES}
_CORE_TESTS = {"core": "paired", "core-unpaired": "unpaired", **{k: "paired" for k in _FILES}}
_SOTA = ("mape-iso", "dde")
_LATENT = ("poms", "dde")
#: the methods of Fig. 5.8 in each source (the thesis' methods only; PoMS-pinv is the book's)
_FIG58 = ("poms", "dde", "mape-iso")
_ALL_BUT_ISO = ("poms", "poms-pinv", "dde")
_SIMILAR = ("the book's ±10 % of the reference's median: the thesis says \"similar\" / \"on par\" / \"the same "
            "value\" without a number")
_BUILD_AND_FILES = {"core": _CORE, **_FILES}

DESIGNS = (
    Design("ch5.eq5.7-steps", "the latent covariance of eq. 5.7 gives decoded steps of the requested size",
           "§5.3.3.1, eqs. 5.3–5.7", "equivalence-constant", rivals=("σ 0.5", "σ 0.1", "σ 0.01", "σ 0.001"),
           units={"": "parent"}, margin=1.0,
           margin_source="the book's factor 2: |log2(decoded step / requested)| ≤ 1 per parent",
           note="Was an exact check on means over seeded draws (issue 40): now an equivalence test per σ over "
                "the collection's parents (each parent's mean squared step over its draws, against σ M), joined "
                "over the four σ of the table (Holm)."),
    Design("ch5.matched-steps", "the matched pseudo-inverse form makes latent steps as large as eq. 5.7's",
           "(this book's correction, §5.3.3.1)", "exact",
           note="A self-check of the book's correction: its factor k is measured so that the medians match; "
                "the check asks that it still does on fresh draws, within a factor 2."),
    Design("ch5.A2-steps", "without the Jacobian, decoded steps explode", "§5.4.2, Fig. 5.5", "unpaired", ">",
           units={"": 300}, margin=10.0,
           margin_source="the book's reading of \"explode\": at least 10 times eq. 5.7's step",
           note="Was an exact check on two rms values of 300 seeded children (issue 40): now each no-Jacobian "
                "child's step length against 10 times each eq. 5.7 child's (300 vs 300)."),
    Design("ch5.A1", "PoMS systematically achieves higher behaviour coverage than MAPE-Iso (the 2D-Striker "
           "excepted: all methods converge to the same value)", "§5.4.4 A1, Fig. 5.3",
           _CORE_TESTS | {"pairs": "unpaired"}, ">", units=_CORE_UNITS | {"pairs": {"smoke": 1, "book": 1}},
           note="Was 'PoMS reaches the highest coverage', against every method of the comparison including the "
                "book's PoMS-pinv (issue 40): the thesis' A1 compares PoMS with MAPE-Iso, on each task but the "
                "2D-Striker (the Panda included)."),
    Design("ch5.5.4.4", "each latent-space method (PoMS, MAPE-IsoLineDD, DDE) covers more than MAPE-Iso at "
           "convergence (Kicker and Panda p = 0.009, highest p of the three pairs)", "§5.4.4",
           {"core": "unpaired", "core-unpaired": "unpaired", **{k: "unpaired" for k in _FILES}}, ">",
           rivals={"core": _LATENT, "core-unpaired": _LATENT, **{k: _LATENT for k in _FILES}},
           units=_CORE_UNITS, at_convergence=True,
           note="The thesis' own test is the two-sided Mann-Whitney-Wilcoxon between independent groups, so the "
                "row stays unpaired; it is worded 'at convergence' (§5.4.4: 'the consistency over multiple seeds "
                "at convergence'), so below the thesis' budget it is not at this scale (issue 40)."),
    Design("ch5.5.4.4-walker", "on the Walker, PoMS alone covers more than MAPE-Iso (p = 0.047; the other latent "
           "methods are inconclusive)", "§5.4.4", "unpaired", ">", units={"core": {"full": 5}},
           at_convergence=True,
           note="Was 'each latent method beats MAPE-Iso' on the Walker, which the thesis calls inconclusive "
                "(p = 0.25) (issue 40); the Walker is in the core comparison at full scale only."),
    Design("ch5.5.3.3.1", "both Jacobian scalings (eq. 5.7 and the pseudo-inverse) achieve similar performance",
           "§5.3.3.1", {"core": "equivalence", "core-unpaired": "equivalence", **{k: "equivalence" for k in _FILES}},
           units=_CORE_UNITS, margin=0.1, margin_source=_SIMILAR),
    Design("ch5.A4", "PoMS outperforms the next best state-of-the-art method by a relative increase of the median "
           "coverage of 15 % (Walker) and 9 % (Kicker)", "§5.4.4 A4", _CORE_TESTS, ">",
           rivals={"core": _SOTA, "core-unpaired": _SOTA, **{k: _SOTA for k in _FILES}},
           units=_CORE_UNITS,
           note="Was 'at least 5 % above every other method', PoMS-pinv included, with a margin the thesis does "
                "not state (issue 40): now PoMS against each state-of-the-art method (intersection-union: above "
                "the next best), with the relative increase over the next best by median and its bootstrap "
                "interval beside the thesis' 15 % / 9 %. The thesis' sentence ends 'at convergence' after the "
                "Strikers' clause; the book reads it as the Strikers' and judges the bipedal rows at any budget."),
    Design("ch5.A4-strikers", "PoMS is on par with the state-of-the-art methods on both Strikers at convergence",
           "§5.4.4 A4", {"core": "equivalence", "core-unpaired": "equivalence"},
           rivals={"core": _SOTA, "core-unpaired": _SOTA}, units={"core": _CORE, "core-unpaired": _CORE},
           margin=0.1, margin_source=_SIMILAR, at_convergence=True,
           note="Was against every method of the comparison, PoMS-pinv included, and not marked at convergence "
                "(issue 40)."),
    Design("ch5.5.4.4-converge", "on the 2D-Striker all methods converge to the same value (p = 0.21)", "§5.4.4",
           {"core": "equivalence", "core-unpaired": "equivalence"},
           rivals={"core": _ALL_BUT_ISO, "core-unpaired": _ALL_BUT_ISO},
           units={"core": _CORE, "core-unpaired": _CORE}, margin=0.1, margin_source=_SIMILAR, at_convergence=True,
           note="Was the highest against the lowest median, both picked from the data (issue 40): now every method "
                "against MAPE-Iso, the reference of §5.4.4's test, fixed in advance."),
    Design("ch5.A2", "PoMS without the Jacobian covers less than PoMS (it behaves like random search)",
           "§5.4.2 A2, Figs. 5.3b–c", "unpaired", "<", units={"small": 1}),
    Design("ch5.A3", "PoMS beats PoMS-PCA on the bipedal tasks", "§5.4.4 A3, Figs. 5.3a–b", "unpaired", ">",
           units={"small": 1}),
    Design("ch5.mixing-best", "region-based mixing performs significantly better than mix-UCB, mix-improvement "
           "and mix-fixed on the Walker and the mixed-scale Kicker", "§5.4.4, Fig. 5.4a–b", "unpaired", ">",
           rivals=("fixed", "ucb", "improvement"), units={"small": {"smoke": 1, "book": 1, "full": 5}},
           note="Was on the normal Kicker and against 'none' too (issue 40): Fig. 5.4(b) is the mixed-scale "
                "Kicker, and the thesis names UCB, improvement and fixed."),
    Design("ch5.mixing-par", "on the Strikers most mixing strategies have on-par performance", "§5.4.4, Fig. 5.4c–d",
           "equivalence", rivals=("none", "fixed", "ucb", "improvement"),
           units={"small": {"smoke": 1, "book": 1, "full": 5}}, margin=0.1, margin_source=_SIMILAR),
    Design("ch5.mixed-half", "PoMS covers less on the mixed-scale Kicker than on the normal one (about half)",
           "Fig. 5.7", "unpaired", "<", units={"small": {"smoke": 1, "book": 1, "full": 5}}),
    Design("ch5.mixed-pca", "PoMS covers more than PoMS-PCA on the mixed-scale Kicker (about 5 %)", "Fig. 5.7",
           "unpaired", ">", units={"small": {"smoke": 1, "book": 1, "full": 5}}),
    Design("ch5.fig5.8-up", "in the case of Bipedal-Kicker and 2D-Striker, there is a slight upwards trend of the "
           "(average) fitness", "§5.4.5, Fig. 5.8", "constant", ">",
           rivals={"core": _FIG58, "core-unpaired": _FIG58, **{k: _FIG58 for k in _FILES}},
           units=_CORE_UNITS,
           note="Was 'no upward trend, as the fitness is not maximised', all runs pooled as independent units "
                "(issue 40): the thesis reports a slight upward trend on these two tasks; now each of the "
                "thesis' methods, its per-run change of the elites' average fitness (end against the run's own "
                "initial archive) against 0, joined over the methods (Holm)."),
    Design("ch5.fig5.8-down", "the Bipedal-Walker experiment shows clear fitness deterioration", "§5.4.5, Fig. 5.8",
           "constant", "<", rivals={"core": _FIG58, "core-unpaired": _FIG58},
           units={"core": {"full": 5}, "core-unpaired": {"full": 5}}),
    Design("ch5.fig5.8-constant", "the Panda-Striker shows mostly constant average fitness values",
           "§5.4.5, Fig. 5.8", "equivalence-constant", rivals={"core": _FIG58, "core-unpaired": _FIG58},
           units={"core": {"full": 5}, "core-unpaired": {"full": 5}}, margin=10.0,
           margin_source="the book's ±10 % change of the average fitness over a run"),
    Design("ch5.bookkeeping", "book-keeping (AE training, Jacobians, selection, archive) is at most a quarter of a "
           "PoMS run", "(this book: where a run's time goes)", "exact",
           note="A self-check on wall-clock shares, not a thesis claim (not tallied)."),
    Design("ch5.diagnosis-A1", "A1 under one diagnosis ingredient: PoMS covers more than MAPE-Iso of the same loop "
           "shape on the Kicker", "§5.4.4 A1, Fig. 5.3", "paired", ">", units={"diagnose": 5},
           note="Declared after the first 15 of the diagnosis' 35 runs had finished (the study predates the "
                "registry); rows appear only once a variant has all 5 seeds."),
    Design("ch5.diagnosis-raises", "(the book's question) the ingredient raises PoMS's coverage above the book's PoMS",
           "—", "paired", ">", units={"diagnose": 5},
           note="A self-check (not tallied); its p is also Holm-adjusted over the variants in the prose."),
)
