"""Checkpoint files of long runs: written so that a fault never leaves a half-written checkpoint,
read so that a damaged one is a one-line error naming the file.

A checkpoint is a folder with ``state.json`` (the run's state, JSON), the
archive (``loop-NNNN.npz``, no pickle) and, for runs with an autoencoder, its
weights (``loop-NNNN.pt``, read with ``weights_only=True``). The writer
(:meth:`thesislib.qd.poms_loop.PoMS.save_checkpoint`) writes the new loop's
files under new names first and replaces ``state.json`` last, atomically, then
deletes the previous loop's files: whatever fails (a full disk, a folder made
read-only, an interrupt), ``state.json`` names a complete set of files.
SIGINT and SIGTERM that arrive while a checkpoint is written wait until it is
complete (:func:`deferred_interrupts`).
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import tempfile
import threading
from pathlib import Path

__all__ = ["CheckpointError", "atomic_write_text", "deferred_interrupts", "read_state", "damaged", "one_line",
           "fsync_file", "fsync_folder"]


class CheckpointError(ValueError):
    """A checkpoint is missing, damaged, of another run or version, or could not be written."""


def one_line(err: BaseException) -> str:
    """An exception as one line: its type and the first line of its message."""
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0]}" if text else type(err).__name__


def damaged(path, err: BaseException) -> CheckpointError:
    """The error for a checkpoint file that exists but cannot be read."""
    return CheckpointError(f"{path} is damaged or truncated ({one_line(err)}); delete the run's folder to start "
                           f"it again, or restore the file")


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder, then rename it into place."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        fsync_folder(path.parent)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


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


@contextlib.contextmanager
def deferred_interrupts():
    """Hold SIGINT and SIGTERM until the block is done, then deliver them (main thread only).

    A signal that arrived is delivered even if the block failed: the user's interrupt wins.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    handlers = {}
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            if signal.getsignal(sig) is not signal.SIG_IGN:  # an ignored signal stays ignored
                handlers[sig] = signal.signal(sig, lambda signum, frame: pending.append(signum))
        yield
    finally:
        for sig, handler in handlers.items():
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)
        if pending:
            signal.raise_signal(pending[0])


def fsync_file(path) -> None:
    """Flush a written file to the disk (so a crash of the machine cannot leave it empty)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def fsync_folder(folder) -> None:
    """Flush a folder's entries (renames, new files) to the disk, where the platform allows it."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
