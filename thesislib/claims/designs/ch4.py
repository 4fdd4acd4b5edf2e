"""The designs of the ch4 claims rows (see :mod:`thesislib.claims.designs`).

Chapter 4's rows are made three times by :mod:`thesislib.qd.studies.chapter4_claims`, from three sources,
the variants of every design here:

* ``"build"``: the notebook's own collections, every add condition with the scale's seeds
  (:func:`thesislib.qd.studies.chapter4.collection_budget`: 1 at smoke, 2 at book, 5 at full), and one
  autoencoder of each kind per collection of the three conditions the thesis trains on, on seed 0's
  collections only (so one collection per dataset at every scale);
* ``"large.json"`` and ``"thousand.json"``: the committed studies under ``book/precomputed/chapter4/``
  (41,000 evaluations per collection; each collection run until it holds 1,000 elites), both every add
  condition with 3 seeds, and the four autoencoders on every seed's collection of the three conditions.

Each row's direction (``expect``) is the thesis'; the thresholds of the rows against a constant are
``margin`` (in the row's unit: cells, or orders of magnitude of T), each with where it comes from.
"""

from .base import Design

#: the seeds of the notebook's collections per scale (chapter4.collection_budget)
_BUILD = {"smoke": 1, "book": 2, "full": 5}
#: the notebook trains its autoencoders on seed 0's collections only: one collection per dataset
_ONE = {"smoke": 1, "book": 1, "full": 1}
#: the committed studies: 3 seeds of every add condition
_FILES = ("large.json", "thousand.json")
#: the datasets the thesis trains its autoencoders on (§4.4): the collections of three add conditions
DATASETS = ("neighbour-different", "timing-last", "random")
#: the add conditions outside the thesis' top three (Figs. 4.2-4.3)
_REST = ("fitness", "timing-first", "neighbour-similar", "hybrid")
_ALL = ("fitness", "random", "timing-first", "timing-last", "neighbour-similar", "neighbour-different", "hybrid")


def _units(build, per_file) -> dict:
    return {"build": dict(build), **{f: per_file for f in _FILES}}


def _top(condition: str) -> Design:
    return Design(
        f"ch4.sizes-{condition}",
        f"{condition} discovers more behaviours than the add conditions outside the top three",
        "§4.3.2, Figs. 4.2–4.3: 'the neighbour-different, timing-last and random add conditions tend to "
        "discover more behaviours compared to other approaches'",
        "unpaired", ">", rivals=_REST, units=_units(_BUILD, 3),
        note="the collections' sizes (filled cells, one per seed) after the same evaluations, against each "
             "condition outside the top three (an intersection-union test: all_of). The committed 1,000-elite "
             "study compares them after the fewest evaluations any of its collections ran.")


DESIGNS: tuple[Design, ...] = (
    *(_top(c) for c in ("neighbour-different", "timing-last", "random")),
    Design(
        "ch4.sizes-few-thousand",
        "collections reach sizes of a few thousand cells (about 40 % of the Kicker grid)",
        "§4.3.2, Fig. 4.3: 3,751–4,593 of 10,000 cells after 2e6 evaluations",
        "constant", ">", units=_units({s: 7 for s in _BUILD}, 7), margin=3000.0,
        margin_source="the book's reading of 'a few thousand': a median size above 3,000 cells (the thesis' "
                      "smallest collection held 3,751)",
        at_convergence=True,
        note="the median size of each of the seven add conditions against 3,000 cells; a number the thesis "
             "reached at 2e6 evaluations per collection, so not at this scale below that budget (the full "
             "scale's 2e6 reaches it). Replaces a beyond_budget row below the budget and a comparison at the full "
             "scale: one test at every scale."),
    Design(
        "ch4.sigma-neighbour-similar",
        "neighbour-similar gives the most correlated parameters",
        "§4.3.2, Fig. 4.4: σ = 0.56; the others 0.20–0.41 ('the dataset with highest parameter correlations')",
        "unpaired", ">", rivals=tuple(c for c in _ALL if c != "neighbour-similar"), units=_units(_BUILD, 3),
        note="σ of the parameter correlations per collection, every collection of a source at the same number "
             "of elites, against each other condition (all_of)."),
    Design(
        "ch4.sigma-neighbour-different",
        "neighbour-different gives the second most correlated parameters",
        "§4.3.2, Fig. 4.4: σ = 0.41 ('neighbour-different having the second highest')",
        "unpaired", ">", rivals=tuple(c for c in _ALL if c not in ("neighbour-similar", "neighbour-different")),
        units=_units(_BUILD, 3),
        note="as ch4.sigma-neighbour-similar, against every condition but neighbour-similar."),
    Design(
        "ch4.tz-cnn",
        "AE-CNN's decoder transforms almost 50 orders of magnitude more than AE-FC's, on every dataset",
        "§4.4, Fig. 4.5: 'the AE-CNN model yields a far greater transformation than the AE-FC model, by almost "
        "50 orders of magnitude, on all of the considered datasets'",
        "constant", ">", rivals=DATASETS, units=_units(_ONE, 3), margin=40.0,
        margin_source="the book's reading of 'almost 50 orders of magnitude': at least 40 orders "
                      "(log10 T_CNN − log10 T_FC ≥ 40)",
        note="per dataset (the collections of one add condition), log10 median T of AE-CNN minus AE-FC's, the two "
             "trained on the same collection, against 40 orders; 'on all of the considered datasets' is an "
             "all_of over the three datasets. Replaced 'at least 2 orders (100×)' pooled over the datasets, "
             "which was not the thesis' magnitude. With 3 collections per dataset (1 in the build) no dataset "
             "can reach p ≤ 0.05: undecidable at every scale of this book; 5 seeds per dataset would decide it."),
    Design(
        "ch4.tz-vae",
        "the VAE's decoder is highly divergent, on every dataset",
        "§4.4, Fig. 4.6: 'the learned decoder imposes a highly divergent mapping, when using any of the "
        "considered datasets for training'",
        "constant", ">", rivals=DATASETS, units=_units(_ONE, 3), margin=4.0,
        margin_source="§4.4: 'in the ideal case, the transformation quantity should be up to a few orders of "
                      "magnitude around 1'; the book reads 'a few' as 4 (as in ch4.tz-fc-well-behaved), so "
                      "'highly divergent' is beyond it: log10 median T above 4",
        note="per dataset, log10 median T of the VAE against 4 orders (T ≫ 1, not against AE-FC: the thesis "
             "says divergent, not more divergent than AE-FC); 'any of the considered datasets' is an all_of over "
             "the three. Replaced 'at least 100× AE-FC's T'. Undecidable at every scale of this book, as "
             "ch4.tz-cnn."),
    Design(
        "ch4.tz-lipschitz-vae",
        "the Lipschitz AE's decoder is less divergent than the VAE's",
        "§4.4, Fig. 4.6: 'the similar issue can be observed with the AE model with Lipschitz regularisation, "
        "although at a lesser extent compared to VAE'",
        "paired", "<", units=_units({s: 3 for s in _BUILD}, 9),
        note="log10 median T, the two models paired by the collection they were trained on, pooled over the "
             "three datasets (3 collections in the build, 9 in a committed study)."),
    Design(
        "ch4.tz-lipschitz-fc",
        "the Lipschitz AE's decoder is more divergent than AE-FC's",
        "§4.4, Fig. 4.6: the Lipschitz AE shows 'the similar issue' (divergence) as the VAE; AE-FC is 'fairly "
        "well-behaved' (in between, as the book reads the figure)",
        "paired", ">", units=_units({s: 3 for s in _BUILD}, 9),
        note="as ch4.tz-lipschitz-vae, against AE-FC."),
    Design(
        "ch4.tz-fc-contractive",
        "AE-FC is contractive on neighbour-different data",
        "§4.4, Figs. 4.5–4.6: 'in the case of the neighbour-different based dataset, also the AE-FC exhibits a "
        "highly contractive decoder transformation'",
        "constant", "<", units=_units(_ONE, 3), margin=0.0,
        margin_source="'contractive' read as median T below 1 (log10 T < 0)",
        note="log10 median T of AE-FC on each neighbour-different collection against 0."),
    Design(
        "ch4.tz-fc-well-behaved",
        "AE-FC is well behaved on random and timing-last data",
        "§4.4, Fig. 4.6: 'the AE learns fairly well-behaved decoder mapping when trained on the datasets "
        "generated via timing-last and random add conditions'",
        "constant", "<", units=_units({s: 2 for s in _BUILD}, 6), margin=4.0,
        margin_source="§4.4: 'in the ideal case, the transformation quantity should be up to a few orders of "
                      "magnitude around 1'; the book reads 'a few' as 4: |log10 median T| below 4",
        note="|log10 median T| of AE-FC on the timing-last and random collections, pooled (2 in the build, 6 in "
             "a committed study), against 4."),
    Design(
        "ch4.training-random",
        "the random-add collection trains slightly better",
        "§4.4, Fig. 4.7: 'training the model with the dataset obtained using MAP-Elites with random add "
        "condition, provides slightly better convergence properties'",
        "unpaired", "<", rivals=("neighbour-different", "timing-last"), units=_units(_ONE, 3),
        note="AE-FC's best held-out loss as a fraction of its first epoch's, per collection, random against each "
             "of the other two datasets (all_of); the collections hold different policies, so absolute losses "
             "are not compared."),
)
