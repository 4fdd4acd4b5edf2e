"""Quality-diversity core (thesis ch. 4-5): archive with add conditions, emitters, the MAP-Elites loop, metrics.

* :mod:`.archive`   :class:`GridArchive` and the seven add conditions of §4.3.2
* :mod:`.emitters`  parent selection, iso and iso+line mutations
* :mod:`.loop`      :class:`MapElites` (ask / evaluate / tell)
* :mod:`.metrics`   coverage, neighbour distances, parameter correlations, average fitness, QD score
* :mod:`.experiment`  chapter 4's collection study (budgets per scale, runs over an executor)
* :mod:`.poms`, :mod:`.mixing`, :mod:`.poms_loop`  PoMS (latent mutation, mixing, Algorithm 2, checkpoints) and baselines
* :mod:`.stats`     curves over seeds, quartiles, Mann-Whitney U
"""

from .archive import ADD_CONDITIONS, ArchiveError, GridArchive
from .emitters import IsoEmitter, IsoLineEmitter, select_parents
from .loop import IterationLog, MapElites
from .metrics import (
    average_fitness,
    correlation_spread,
    coverage,
    neighbour_distance_map,
    parameter_correlation,
    qd_score,
)

__all__ = ["ADD_CONDITIONS", "ArchiveError", "GridArchive", "IsoEmitter", "IsoLineEmitter", "select_parents",
           "IterationLog", "MapElites", "average_fitness", "correlation_spread", "coverage",
           "neighbour_distance_map", "parameter_correlation", "qd_score"]
