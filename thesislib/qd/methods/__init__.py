"""Chapter 5's methods by name: the registry, the run configuration, and building a run from it.

* :mod:`.registry`  one :class:`Method` per name (Table 5.1): emitter, model, defaults
* :mod:`.config`    :class:`RunConfig`, one run's hyper-parameters, every field documented
* :mod:`.build`     :func:`make_run`: a :class:`Run` (the core :class:`~thesislib.qd.core.loop.MapElites` loop
  with the RunConfig it was built from) from a RunConfig
"""

from .build import Run, make_run
from .config import RunConfig
from .registry import METHOD_NAMES, METHODS, TABLE_5_1, Method, get_method, table_latent

__all__ = ["Method", "METHODS", "METHOD_NAMES", "TABLE_5_1", "get_method", "table_latent",
           "RunConfig", "make_run", "Run"]
