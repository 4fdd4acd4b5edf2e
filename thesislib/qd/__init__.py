"""Quality diversity (thesis ch. 4-5), in four layers that import only downwards.

* :mod:`.core`     archive, operators, emitters, bandit, mixing, the latent mutation, retraining, the
                   MAP-Elites loop, metrics: the algorithm, which knows no method names and no files
* :mod:`.methods`  the method registry (Table 5.1), :class:`RunConfig`, :func:`make_run`
* :mod:`.io`       checkpoints, run folders, precomputed summaries
* :mod:`.studies`  chapter 4's and chapter 5's plans and batch runners (what the command line calls)

The names a reader needs are re-exported here, e.g. ``from thesislib.qd import MapElites, IsoEmitter,
RunConfig, make_run``.
"""

from .core import (
                   ADD_CONDITIONS,
                   AddStatus,
                   ArchiveError,
                   DDEEmitter,
                   Emitter,
                   GridArchive,
                   IsoEmitter,
                   IsoLineEmitter,
                   LatentEmitter,
                   LogEntry,
                   MapElites,
                   RandomEmitter,
                   Retraining,
                   average_fitness,
                   correlation_spread,
                   coverage_percent,
                   neighbour_distance_map,
                   parameter_correlation,
                   qd_score,
                   select_parents,
)
from .io import checkpoints, resume, run_loops
from .methods import METHOD_NAMES, METHODS, Run, RunConfig, get_method, make_run

__all__ = ["ADD_CONDITIONS", "AddStatus", "ArchiveError", "GridArchive", "Emitter", "IsoEmitter", "IsoLineEmitter",
           "RandomEmitter", "DDEEmitter", "LatentEmitter", "select_parents", "LogEntry", "MapElites", "Retraining",
           "METHODS", "METHOD_NAMES", "get_method", "RunConfig", "make_run", "Run", "checkpoints", "resume",
           "run_loops", "average_fitness", "correlation_spread", "coverage_percent", "neighbour_distance_map",
           "parameter_correlation", "qd_score"]
