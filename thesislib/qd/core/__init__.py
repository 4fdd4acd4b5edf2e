"""The quality-diversity core (thesis ch. 4-5): archive, operators, emitters, the MAP-Elites loop.

It imports nothing from the layers above it (methods, io, studies): a loop is
built from an emitter and an optional retraining hook, whatever made them.

* :mod:`.archive`     :class:`GridArchive`, the seven add conditions of §4.3.2, :class:`AddStatus`
* :mod:`.operators`   variation operators as pure functions: parent selection, Iso, Iso+LineDD, DDE's crossover
* :mod:`.latent`      PoMS's Jacobian-scaled latent mutation (eqs. 5.3-5.7)
* :mod:`.bandit`      the UCB1 bandit (DDE's arms, UCB mixing)
* :mod:`.mixing`      latent vs parameter-space children (§5.3.3.2)
* :mod:`.emitters`    ask / tell emitters: Iso, Iso+LineDD, random, DDE, PoMS's latent emitter
* :mod:`.retraining`  the loop hook that retrains the manifold model and keeps reconstruction errors
* :mod:`.loop`        :class:`MapElites` (ask / evaluate / tell, loops) and :class:`LogEntry`
* :mod:`.accounting`  what each kind of child did in an iteration (made, new cell, replaced, failed)
* :mod:`.metrics`     coverage, neighbour distances, parameter correlations, average fitness, QD score
"""

from .archive import ADD_CONDITIONS, AddStatus, ArchiveError, GridArchive
from .emitters import DDEEmitter, Emitter, IsoEmitter, IsoLineEmitter, LatentEmitter, RandomEmitter
from .latent import LatentMutation
from .loop import EmptyStart, LogEntry, MapElites
from .metrics import (
                      average_fitness,
                      correlation_spread,
                      coverage_percent,
                      neighbour_distance_map,
                      parameter_correlation,
                      qd_score,
)
from .operators import iso, iso_line, reconstructive_crossover, select_parents
from .retraining import Retraining

__all__ = ["ADD_CONDITIONS", "AddStatus", "ArchiveError", "GridArchive", "Emitter", "IsoEmitter", "IsoLineEmitter",
           "RandomEmitter", "DDEEmitter", "LatentEmitter", "LatentMutation", "LogEntry", "MapElites", "EmptyStart",
           "Retraining", "select_parents", "iso", "iso_line", "reconstructive_crossover", "average_fitness",
           "correlation_spread", "coverage_percent", "neighbour_distance_map", "parameter_correlation", "qd_score"]
