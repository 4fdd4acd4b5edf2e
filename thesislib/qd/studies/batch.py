"""Running chapter 5's jobs into a runs folder: one run per folder, checkpointed, resumable, failures kept apart.

:func:`start_or_resume` is one run in one folder: a new run of a configuration,
or the continuation of the checkpoint there. :class:`Batch` runs a list of jobs
``[(RunConfig, loops), ...]`` one after another into ``root / run_name(config)``
(:func:`~thesislib.qd.io.runs.run_name`): finished runs are skipped, unfinished
ones resumed, and a run that fails (a damaged checkpoint, workers that keep
dying) is recorded and the others go on. Several calls may work on one folder at
once (one core each, say, where a run's training uses one): each run is claimed
by a file lock under ``root / ".claims"`` while a call makes it, and a call skips
a run another call holds. ``python -m thesislib chapter5 --run``
and ``run`` are thin layers over these two.
"""

from __future__ import annotations

import fcntl
from pathlib import Path
from typing import Callable

from ...files import one_line
from ..core.loop import MapElites
from ..io import checkpoints
from ..io.checkpoints import CheckpointError
from ..io.runs import run_name
from ..methods.build import make_run
from ..methods.config import RunConfig

__all__ = ["start_or_resume", "Batch", "check_stop_size"]


def check_stop_size(stop_size):
    """``stop_size`` if it is ``None`` or a positive integer (a ValueError naming it otherwise)."""
    if stop_size is not None and (isinstance(stop_size, bool) or not isinstance(stop_size, int) or stop_size < 1):
        raise ValueError(f"stop_size must be a positive integer of elites or None; got {stop_size!r}")
    return stop_size


def start_or_resume(folder, config: RunConfig | None, loops: int | None, executor=None, scale: str | None = None,
                    progress: bool = False, build: Callable = make_run, stop_size: int | None = None,
                    engine: str | None = None) -> MapElites:
    """Run ``config`` for ``loops`` loops in ``folder``, checkpointing after each; with ``config=None``,
    continue the checkpoint in ``folder`` up to ``loops`` (default: the loops it was started for).
    ``build(config, executor)`` makes a new run (default :func:`~thesislib.qd.methods.build.make_run`;
    chapter 4's collections name their random streams their own way). ``stop_size``: a new run stops
    early once its archive holds that many elites (:attr:`MapElites.stop_size`); a resumed one keeps its own.
    ``engine``: a resumed run's engine, if not its checkpoint's (a new one takes ``config.engine``).

    A new run refuses a folder that already holds a checkpoint (:class:`CheckpointError`).
    """
    folder = Path(folder)
    if config is None:
        run = checkpoints.resume(folder, executor, engine=engine)
        loops = loops or run.target_loops
    else:
        if (folder / "state.json").exists():
            raise CheckpointError(f"{folder} already holds a checkpoint; use --resume to continue it")
        run = build(config, executor)
        run.meta["scale"] = scale
        run.stop_size = check_stop_size(stop_size)
    return checkpoints.run_loops(run, int(loops), folder, progress=progress)


class Batch:
    """Jobs ``[(config, loops), ...]`` run one after another into ``root`` (see the module docstring).

    ``report(line, ok)`` hears one line per finished or failed run; ``build`` makes a new run (see
    :func:`start_or_resume`); ``stop_size``: every run stops once its archive holds that many elites
    (also a resumed run, whatever it was started with: the plan's stop size is written into its
    checkpoint first; a checkpoint past the first one that held that many is refused, since a run with
    that stop size would have ended there). After :meth:`run`: ``done`` counts
    the runs completed, ``failed`` lists ``"<run name>: <error>"`` lines, ``skipped`` the runs another
    call held (see the module docstring), ``current`` is the folder of the run in progress (for an
    interrupt's message).
    """

    def __init__(self, jobs, root, scale: str, report: Callable[[str, bool], None] | None = None,
                 progress: bool = True, build: Callable = make_run, stop_size: int | None = None):
        self.jobs, self.root, self.scale, self.build = list(jobs), Path(root), scale, build
        self.stop_size = check_stop_size(stop_size)
        self.report = report or (lambda line, ok: None)
        self.progress = progress
        self.done = 0
        self.failed: list[str] = []
        self.skipped: list[str] = []
        self.current: Path | None = None

    def _claim(self, name: str):
        """An open file holding this call's lock on run ``name``, or ``None`` if another call holds it
        (the lock ends with the file's closing, or the process's end)."""
        path = self.root / ".claims" / (name.replace("/", "+") + ".lock")
        path.parent.mkdir(parents=True, exist_ok=True)
        f = open(path, "w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.close()
            return None
        return f

    def _one(self, config: RunConfig, loops: int, executor) -> MapElites:
        folder = self.current = self.root / run_name(config)
        if not (folder / "state.json").exists():
            return start_or_resume(folder, config, loops, executor, self.scale, self.progress, self.build,
                                   self.stop_size)
        run = checkpoints.resume(folder, executor, expect=config, engine=config.engine)  # any engine: same bits
        if run.config != config:
            raise CheckpointError(f"{folder} holds a run with another configuration than the plan's at "
                                  f"{self.scale} scale; move it away or use another --out")
        if self.stop_size is not None:
            first = next((k for k, size in enumerate(run.checkpoint_sizes()) if size >= self.stop_size), None)
            if first is not None and first < run.loop:
                raise CheckpointError(f"{folder}: its archive held {self.stop_size} elites at the checkpoint of loop "
                                      f"{first}, before this one of loop {run.loop}; a run that stops at that size "
                                      "would have stopped there: start it anew in another folder")
        if run.stop_size != self.stop_size:  # the plan's stop size, written down before the run goes on
            run.stop_size = self.stop_size
            checkpoints.save(run, folder)
        if run.loop < loops and not run.reached_stop_size:
            return checkpoints.run_loops(run, loops, folder, progress=self.progress)
        return run

    def run(self, executor=None) -> "Batch":
        n = len(self.jobs)
        for k, (config, loops) in enumerate(self.jobs, 1):
            name = run_name(config)
            claim = self._claim(name)
            if claim is None:
                self.skipped.append(name)
                self.report(f"[{k}/{n}] {name}: skipped (another call into {self.root} is making it)", True)
                continue
            try:
                run = self._one(config, loops, executor)
            except Exception as err:  # this run's own fault (WorkerLost included): record it, run the others
                self.failed.append(f"{name}: {one_line(err)}")
                self.report(f"[{k}/{n}] {name}: FAILED ({one_line(err)})", False)
                continue
            finally:
                claim.close()
            self.done += 1
            last = run.log[-1]
            self.report(f"[{k}/{n}] {name}: {last.evaluations} evaluations, {100 * last.coverage:.2f} % coverage",
                        True)
        return self
