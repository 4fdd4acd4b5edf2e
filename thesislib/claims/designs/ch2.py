"""The designs of the ch2 claims rows (see :mod:`thesislib.claims.designs`).

Notebook ``notebooks/ch2_background.md`` (chapter id ``ch2_background``), one design per row, in
the table's order. Its sizes per scale (the notebook's first cell): ``N_PATHS`` prior sample paths per
lengthscale (40 / 400 / 2000 at smoke / book / full), judged as the means of ``N_BATCHES = 20`` batches
of paths at every scale; ``N_OBS_SETS`` observation sets for the posterior-std row (10 / 20 / 50);
``N_DESIGN_SEEDS`` random designs for the uncertainty-sampling row (3 / 20 / 50).
"""

from .base import Design

#: batches the up-crossing counts of each lengthscale are judged in (N_PATHS / 20 paths each)
N_BATCHES = 20
_BATCHES = {"smoke": N_BATCHES, "book": N_BATCHES, "full": N_BATCHES}
_LENGTHSCALES = ("σl = 0.04", "σl = 0.08", "σl = 0.16", "σl = 0.32")

DESIGNS: tuple[Design, ...] = (
    Design(
        "ch2.valid-kernels",
        "The SE, Matérn and RQ kernels are valid covariances with the Euclidean distance in any dimension",
        "§2.2.3.2 with d from §3.3.2",
        "exact",
        note="A deterministic computation: the smallest eigenvalue of each kernel's matrix on 60 fixed points "
             "in 2-D (drawn once from a seeded generator, but what is checked is linear algebra on them, "
             "decided up to round-off, not a noisy quantity).",
    ),
    Design(
        "ch2.periodic-euclidean",
        "The periodic kernel is a valid covariance with the Euclidean distance in any dimension",
        "§2.2.3.2 with d from §3.3.2",
        "exact",
        note="A deterministic counterexample: one clearly negative eigenvalue on 60 fixed points in 2-D "
             "refutes validity in any dimension; the per-dimension form on the same points is shown beside it.",
    ),
    Design(
        "ch2.rq-large-alpha",
        "With α = D/2 = 500 the RQ kernel is indistinguishable from SE",
        "Fig. 2.5 (σl = 0.3)",
        "exact",
        note="A deterministic computation on the evenly spaced points of Fig. 2.5: max |K_RQ − K_SE| below "
             "1e-3 (the book's reading of 'indistinguishable' in a heat map).",
    ),
    Design(
        "ch2.rq-small-alpha",
        "With a small α (0.5) the RQ kernel differs from SE",
        "§2.2.3.2",
        "exact",
        note="A deterministic computation on the points of Fig. 2.5: max |K_RQ − K_SE| above 1e-2.",
    ),
    Design(
        "ch2.period",
        "The period p is the distance between repetitions",
        "§2.2.3.2, Fig. 2.5 (p = 0.1)",
        "exact",
        note="A deterministic computation: k(0, j·p) = σf² for j = 1, 2, 7 up to round-off.",
    ),
    Design(
        "ch2.roughness",
        "A shorter lengthscale gives rougher functions (more zero up-crossings)",
        "§2.2.3.2 (qualitative)",
        "unpaired",
        expect=">",
        units={"": _BATCHES},
        note="Up-crossings of SE prior paths at σl = 0.04 against σl = 0.32, unpaired (independent paths), "
             "each side the means of 20 batches of N_PATHS / 20 paths (smoke 2, book 20, full 100 paths a "
             "batch). Before, the per-path counts were compared: at full scale (2000 + 2000 paths) the exact "
             "test's number of splits is too large for a float (the smallest p overflows), so the paths are "
             "batched at every scale, as in the Rice row; 20 + 20 batches reach p = 7e-12.",
    ),
    Design(
        "ch2.rice-rate",
        "The number of up-crossings follows Rice's rate 1/(2π σl)",
        "Rice's formula for the SE kernel (the book's eq. eq-rice, §2.2.3.2)",
        "equivalence-constant",
        rivals=_LENGTHSCALES,
        units={"": _BATCHES},
        margin=0.2,
        margin_source="the book's choice, fixed before the runs: the thesis states no tolerance. Rice's "
                      "formula is exact for the expected count, so only sampling (and crossings the 600-point "
                      "grid misses, far below 1 %) can move it; ±20 % of the rate is a fifth of the step "
                      "between neighbouring lengthscales (rates a factor 2 apart), so a wrong law is still "
                      "told apart, and at book scale the 400 paths at σl = 0.32 (mostly 0 or 1 crossings a path, a "
                      "standard deviation near 0.5, so a standard error near 5 % of the rate 0.5) can "
                      "usually show it; ±10 % could not there (a pilot on 20 seed streams other than the "
                      "notebook's: holds in 15 at book scale, the others inconclusive at σl = 0.32; 10 of 10 "
                      "at full scale)",
        note="Was exact(z < 3) on seeded, noisy counts (a threshold on a z-score, no test). Now an equivalence "
             "test (TOST, against the constant Rice rate) at each of the four lengthscales, joined by all_of: "
             "each must hold. The unit is the mean count of a batch of N_PATHS / 20 paths, not a path: per-path "
             "counts are small integers (at σl = 0.32 mostly 0 or 1), and the signed-rank test on them would "
             "judge their pseudo-median, not the mean Rice's formula gives; batch means are near-normal and "
             "symmetric, so the test judges the mean. 20 batches reach 1/2^20 (sampled sign flips: 5e-5).",
    ),
    Design(
        "ch2.posterior-gpytorch",
        "Eq. 2.17 is the Gaussian conditional; the book's kernels and posterior equal gpytorch's",
        "eqs. 2.16–2.17",
        "exact",
        note="A deterministic computation: the largest difference to the direct solve and to gpytorch, on "
             "fixed (seeded) points and data, must be below 1e-6; the differences are round-off, whatever "
             "the points.",
    ),
    Design(
        "ch2.std-distance",
        "Points far from the data have a higher posterior variance (the model uncertainty)",
        "§3.3.2",
        "constant",
        expect=">",
        units={"": {"smoke": 10, "book": 20, "full": 50}},
        note="Was exact(ρ > 0.9) on one seeded set of 7 observations (a threshold the book chose, on one "
             "draw). Now the Spearman correlation between the distance to the nearest observation and the "
             "posterior std over the line, for N_OBS_SETS sets of 7 observations drawn like the example's "
             "(Matérn 5/2, σl = 0.15), against 0 (no association): the thesis says 'higher', a direction, "
             "not a strength. 10 / 20 / 50 sets reach 1/2^10, 1/2^20, 1/2^50 (sampled sign flips beyond 17: "
             "5e-5).",
    ),
    Design(
        "ch2.uncertainty-sampling",
        "Sampling where the model is most uncertain reduces the uncertainty faster than random sampling",
        "motivation of the UIDF, §3.3.3",
        "constant",
        expect=">",
        units={"": {"smoke": 3, "book": 20, "full": 50}},
        note="The mean posterior std after N_TRIALS picks of N_DESIGN_SEEDS random designs against the one "
             "max-variance design (deterministic but for its tie-breaks), a constant. 3 random designs at "
             "smoke scale cannot reach 0.05 (1/8): undecidable there.",
    ),
)
