"""Informed Search (thesis chapter 3): active learning over a discretised movement-parameter space.

* :mod:`.grid`       the parameter grid and the 140 test targets
* :mod:`.pidf`       the penalisation density (eq. 3.1)
* :mod:`.selection`  SIDF normalisation, next-trial selection, the stopping rule
* :mod:`.search`     the loop (Algorithm 1) and the baselines
* :mod:`.testing`    model inversion (eq. 3.4) and test-set scoring
* :mod:`.transfer`   re-running the successful trials in a changed environment (§3.3.4)
* :mod:`.experiment` chapter 3's budgets per scale and learning curves
* :mod:`.plots`, :mod:`.summaries`  the chapter's figures and the GP-update cost measurement
"""

from .grid import TEST_ANGLES, TEST_DISTANCES, ParameterGrid, test_targets
from .pidf import Penalisation
from .search import SEARCH_METHODS, Search, SearchConfig, TrialRecord
from .selection import StoppingRule, normalise, select_next
from .testing import TestResult, assess_models, constant_guess_error, invert
from .transfer import TransferResult, transfer

__all__ = [
    "TEST_ANGLES",
    "TEST_DISTANCES",
    "ParameterGrid",
    "test_targets",
    "Penalisation",
    "SEARCH_METHODS",
    "Search",
    "SearchConfig",
    "TrialRecord",
    "StoppingRule",
    "normalise",
    "select_next",
    "TestResult",
    "constant_guess_error",
    "assess_models",
    "invert",
    "TransferResult",
    "transfer",
]
