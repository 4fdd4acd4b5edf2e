"""Quality-diversity core (thesis ch. 4-5): one MAP-Elites loop with pluggable emitters.

* :mod:`.archive`     :class:`GridArchive` and the seven add conditions of §4.3.2
* :mod:`.emitters`    ask / tell emitters: Iso, Iso+LineDD, random, DDE, PoMS's latent emitter
* :mod:`.bandit`      the UCB1 bandit (DDE's arms, UCB mixing)
* :mod:`.mixing`      latent vs parameter-space children (§5.3.3.2)
* :mod:`.poms`        the Jacobian-scaled latent mutation (eqs. 5.3-5.7)
* :mod:`.retraining`  the loop hook that retrains the manifold model and keeps reconstruction errors
* :mod:`.loop`        :class:`MapElites` (ask / evaluate / tell, loops) and :class:`LogEntry`
* :mod:`.checkpoints` atomic checkpoints of a run, and exact resume
* :mod:`.methods`     the method registry (one place per method name, Table 5.1)
* :mod:`.config`      :class:`RunConfig`, one chapter-5 run, every field documented
* :mod:`.collection_study`  chapter 4's add-condition study (budgets per scale, runs over an executor)
* :mod:`.chapter5_plan`     chapter 5's budgets, comparisons and jobs
* :mod:`.runs`        run summaries, in memory or read back from checkpoint folders
* :mod:`.metrics`     coverage, neighbour distances, parameter correlations, average fitness, QD score
* :mod:`.stats`       curves over seeds, quartiles, Mann-Whitney U
"""

from .archive import ADD_CONDITIONS, ArchiveError, GridArchive
from .config import RunConfig
from .emitters import (DDEEmitter, Emitter, IsoEmitter, IsoLineEmitter, LatentEmitter, RandomEmitter,
                       select_parents)
from .loop import LogEntry, MapElites
from .methods import METHOD_NAMES, METHODS, get_method
from .metrics import (
    average_fitness,
    correlation_spread,
    coverage,
    neighbour_distance_map,
    parameter_correlation,
    qd_score,
)
from .retraining import Retraining

__all__ = ["ADD_CONDITIONS", "ArchiveError", "GridArchive", "RunConfig", "Emitter", "IsoEmitter", "IsoLineEmitter",
           "RandomEmitter", "DDEEmitter", "LatentEmitter", "select_parents", "LogEntry", "MapElites", "METHODS",
           "METHOD_NAMES", "get_method", "Retraining", "average_fitness", "correlation_spread", "coverage",
           "neighbour_distance_map", "parameter_correlation", "qd_score"]
