"""Checkpoint files of long runs: written so that a fault never leaves a half-written checkpoint,
read so that a damaged one is a one-line error naming the file.

A checkpoint is a folder with ``state.json`` (the run's state, JSON: its
configuration, generator states, the emitter's and the model hook's state, the
log), the archive (``loop-NNNN.npz``, no pickle) and, for runs with a manifold
model, its weights (``loop-NNNN.pt``, ``state_dict``, read with
``weights_only=True``) and, if its bookkeeping keeps arrays too large for JSON (the
dataset of the ``authors`` bookkeeping), those (``loop-NNNN-retraining.npz``).
:func:`save` writes the new loop's files under new names first and replaces ``state.json`` last, atomically, then
deletes the previous loop's files: whatever fails (a full disk, a folder made read-only, an
interrupt), ``state.json`` names a complete set of files. SIGINT and SIGTERM
that arrive while a checkpoint is written wait until it is complete
(:func:`thesislib.interrupts.deferred_interrupts`). :func:`resume` continues the run; the result
equals an uninterrupted run with the same seed; :func:`run_loops` runs a run's
loops with a checkpoint after each, and lets its model's fits save their state into
the folder as they go (``fit.pt``, :class:`thesislib.manifold.FitCheckpoint`), so
that a run killed in the middle of a fit of hours goes on with it. Every file goes through the library's one
atomic writer, :func:`thesislib.files.atomic_write`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
from pathlib import Path

import numpy as np
import torch

from ...files import atomic_write, atomic_write_text, fsync_folder, one_line
from ...interrupts import deferred_interrupts
from ...manifold import FitCheckpoint
from ..core.archive import ArchiveError, GridArchive
from ..core.loop import LogEntry, MapElites
from ..methods.build import Run, make_run
from ..methods.config import RunConfig

__all__ = ["CheckpointError", "CHECKPOINT_VERSION", "FIT_SAVE_SECONDS", "save", "resume", "run_loops", "read_state",
           "damaged"]

#: the layout of ``state.json`` this thesislib writes and reads (1: the separate PoMS loop, before issue 11)
CHECKPOINT_VERSION = 2


class CheckpointError(ValueError):
    """A checkpoint is missing, damaged, of another run or version, or could not be written."""


def damaged(path, err: BaseException) -> CheckpointError:
    """The error for a checkpoint file that exists but cannot be read."""
    return CheckpointError(f"{path} is damaged or truncated ({one_line(err)}); delete the run's folder to start "
                           f"it again, or restore the file")


def read_state(path: Path) -> dict:
    """``state.json`` as a dict, or a :class:`CheckpointError` naming the file."""
    if not path.exists():
        raise CheckpointError(f"no checkpoint to resume in {path.parent} (state.json is missing)")
    try:
        state = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise damaged(path, err) from None
    if not isinstance(state, dict):
        raise damaged(path, TypeError("not a JSON object"))
    return state


# -- a run's checkpoint ---------------------------------------------------------
def _rng_state(rng) -> dict:
    return rng.bit_generator.state


def save(run, folder) -> Path:
    """Write the checkpoint of ``run`` (a :class:`~thesislib.qd.core.loop.MapElites` built by
    :func:`~thesislib.qd.methods.build.make_run`) at its current loop into ``folder``.

    New files first, ``state.json`` last and atomically, the previous loop's files deleted after:
    if anything fails, the previous checkpoint stays whole, and a :class:`CheckpointError` names
    the folder. SIGINT / SIGTERM wait until the checkpoint is complete.
    """
    if not isinstance(run, Run):
        raise CheckpointError("only a run built from a RunConfig (thesislib.qd.make_run) can be checkpointed: "
                              "its configuration is what resume rebuilds it from")
    folder = Path(folder)
    tag = f"loop-{run.loop:04d}"
    written: list[Path] = []
    with deferred_interrupts():
        try:
            folder.mkdir(parents=True, exist_ok=True)
            written.append(folder / f"{tag}.npz")
            run.archive.save(written[-1])
            if run.retraining is not None:
                written.append(folder / f"{tag}.pt")
                atomic_write(written[-1], lambda tmp: torch.save(run.retraining.model.state_dict(), tmp), ".pt")
                arrays = run.retraining.arrays()
                if arrays:
                    written.append(folder / f"{tag}-retraining.npz")
                    atomic_write(written[-1], lambda tmp: np.savez(tmp, **arrays), ".npz")
            atomic_write_text(folder / "state.json", json.dumps(_state(run, tag)))
        except (OSError, RuntimeError) as err:  # torch.save reports a full disk as a RuntimeError
            previous = _previous_tag(folder)
            for path in written:  # files of the checkpoint that could not be completed
                if path.name.split(".")[0].split("-retraining")[0] != previous:
                    with contextlib.suppress(OSError):
                        path.unlink()
            kept = (f"the checkpoint of loop {int(previous.split('-')[-1])} there is intact" if previous
                    else "there is no earlier checkpoint there")
            reason = getattr(err, "strerror", None) or one_line(err)
            raise CheckpointError(f"could not write the checkpoint of loop {run.loop} into {folder}: "
                                  f"{reason}; {kept}") from None
        fsync_folder(folder)  # the new files are on the disk before the old ones go
        for old in folder.glob("loop-*"):
            if not old.name.startswith(tag):
                with contextlib.suppress(OSError):
                    old.unlink()
    return folder


def _previous_tag(folder: Path) -> str | None:
    try:
        return read_state(folder / "state.json").get("tag")
    except CheckpointError:
        return None


def _state(run, tag: str) -> dict:
    return {
        "version": CHECKPOINT_VERSION, "method": run.config.method, "env": run.config.env,
        "config": run.config.to_dict(), "tag": tag, "loop": run.loop, "target_loops": run.target_loops,
        "stop_size": run.stop_size, "iteration": run.iteration, "evaluations": run.evaluations,
        "rng": _rng_state(run.rng), "archive_rng": _rng_state(run.archive.rng), "emitter": run.emitter.state_dict(),
        "retraining": None if run.retraining is None else run.retraining.state_dict(),
        "log": [e.to_dict() for e in run.log], "timing": run.timing, "meta": run.meta,
    }


def resume(folder, executor=None, expect=None, engine: str | None = None):
    """Continue the run checkpointed in ``folder``; ``expect`` (a RunConfig), when given, must match its
    method and environment; ``engine``: step its episodes on this engine rather than the checkpoint's
    (they give the same evaluations; the next checkpoint records it). Returns a
    :class:`~thesislib.qd.core.loop.MapElites`."""
    folder = Path(folder)
    path = folder / "state.json"
    state = read_state(path)

    try:
        return _restore(folder, path, state, executor, expect, engine)
    except (CheckpointError, ArchiveError):
        raise
    except (KeyError, TypeError, ValueError, IndexError) as err:  # a field missing or of the wrong kind
        raise damaged(path, err) from None


def _restore(folder: Path, path: Path, state: dict, executor, expect, engine: str | None = None) -> MapElites:
    if state.get("version") != CHECKPOINT_VERSION:
        raise CheckpointError(f"{path}: checkpoint version {state.get('version')!r}, this thesislib "
                              f"reads version {CHECKPOINT_VERSION}")
    config = RunConfig.from_dict(state["config"])  # a checkpoint written before the engine field: compiled
    if engine is not None:
        config = dataclasses.replace(config, engine=engine)
    if expect is not None and (expect.method != state["method"] or expect.env != state["env"]):
        raise CheckpointError(f"{path} is a {state['method']} run on {state['env']}, not "
                              f"{expect.method} on {expect.env}")
    run = make_run(config, executor)
    npz = folder / f"{state['tag']}.npz"
    try:
        run.archive = GridArchive.load(npz, env=config.env, rng=run.archive.rng)
    except FileNotFoundError:
        raise CheckpointError(f"{npz} is missing: {path} names it as the archive of loop {state['loop']}") from None
    except ArchiveError:
        raise
    except Exception as err:  # a truncated zip, a missing array, bad JSON in its header...
        raise damaged(npz, err) from None
    if run.retraining is not None:
        pt = folder / f"{state['tag']}.pt"
        try:
            weights = torch.load(pt, weights_only=True)
        except FileNotFoundError:
            raise CheckpointError(f"{pt} is missing: {path} names it as the model of loop {state['loop']}") from None
        except Exception as err:  # a truncated zip archive, a foreign pickle...
            raise damaged(pt, err) from None
        try:
            run.retraining.model.load_state_dict(weights)
        except (RuntimeError, KeyError, TypeError) as err:
            raise damaged(pt, err) from None
        run.retraining.load_state_dict(state["retraining"])
        if run.retraining.bookkeeping != "book":
            npz = folder / f"{state['tag']}-retraining.npz"
            try:
                with np.load(npz, allow_pickle=False) as data:
                    run.retraining.load_arrays({k: data[k] for k in data.files})
            except FileNotFoundError:
                raise CheckpointError(f"{npz} is missing: {path} names it as the model hook's arrays of loop "
                                      f"{state['loop']}") from None
            except Exception as err:
                raise damaged(npz, err) from None
    run.rng.bit_generator.state = state["rng"]
    run.archive.rng.bit_generator.state = state["archive_rng"]
    run.emitter.load_state_dict(state["emitter"])
    run.loop, run.iteration, run.evaluations = state["loop"], state["iteration"], state["evaluations"]
    run.target_loops = state["target_loops"]
    run.stop_size = state.get("stop_size")  # absent in checkpoints written before stop sizes existed
    if run.stop_size is not None and (isinstance(run.stop_size, bool) or not isinstance(run.stop_size, int)
                                      or run.stop_size < 1):
        raise TypeError(f"stop_size must be a positive integer or null; got {run.stop_size!r}")
    run.log = [LogEntry(**e) for e in state["log"]]
    run.timing = dict(state.get("timing", run.timing))
    run.meta = dict(state.get("meta", {}))
    return run


#: how often a run's model fit saves its state into the run's folder (seconds of wall time): a fit that
#: outlasts its process (the thesis' training on thousands of elites can take hours) resumes from there
FIT_SAVE_SECONDS = 600.0


def run_loops(run: MapElites, loops: int, folder=None, progress: bool = False) -> MapElites:
    """Run ``run`` until ``loops`` loops are done (:meth:`MapElites.run_loops`), writing a checkpoint
    into ``folder`` after the initial batch and after every loop (none if ``folder`` is ``None``); a
    model's fit saves its state there every :data:`FIT_SAVE_SECONDS` as it goes (``fit.pt``, gone when the
    fit ends), so that a run resumed in the middle of a long fit goes on with it."""
    after = None if folder is None else (lambda r: save(r, folder))
    if folder is not None and run.retraining is not None:
        run.retraining.fit_checkpoint = FitCheckpoint(Path(folder), every_seconds=FIT_SAVE_SECONDS)
    return run.run_loops(loops, after_each=after, progress=progress)
