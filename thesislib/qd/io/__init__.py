"""Runs on disk: checkpoints, run folders and committed precomputed summaries.

Every file here goes through the library's one atomic writer
(:func:`thesislib.files.atomic_write`) and is read without pickle.

* :mod:`.checkpoints`  a run's checkpoint (``save``, ``resume``), and ``run_loops`` with a checkpoint per loop
* :mod:`.runs`         run summaries, in memory or read back from checkpoint folders; run folder names
* :mod:`.provenance`   how a runs folder was made (every call, its machine, a heartbeat), for both chapters
* :mod:`.precomputed`  chapter-5 runs folders summarised with their provenance into one committed JSON file
"""

from .checkpoints import CheckpointError, resume, run_loops, save
from .runs import RunsError, load_run, load_runs, run_name, summarise

__all__ = ["CheckpointError", "save", "resume", "run_loops", "RunsError", "summarise", "run_name", "load_run",
           "load_runs"]
