"""Writing files so that a fault never leaves half of one: the library's one atomic writer.

Every file thesislib writes that a later step reads back (checkpoints, archives,
claims tables, precomputed summaries) goes through :func:`atomic_write`: the
content is written to a temporary file in the target's folder, flushed to the
disk, and renamed over the target. A full disk, an interrupt or a crash of the
machine leaves either the previous file or the new one, never a mix, and no
temporary file behind. A group of writes that must complete together (a
checkpoint's files) holds SIGINT / SIGTERM meanwhile
(:func:`thesislib.interrupts.deferred_interrupts`).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

__all__ = ["atomic_write", "atomic_write_text", "fsync_file", "fsync_folder", "one_line"]


def one_line(err: BaseException) -> str:
    """An exception as one line: its type and the first line of its message."""
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0]}" if text else type(err).__name__


def atomic_write(path, write, suffix: str = ".tmp") -> Path:
    """Write a file atomically: ``write(tmp)`` fills a temporary file in ``path``'s folder, which is
    flushed to the disk and renamed into place. If anything fails (a full disk, an interrupt), no
    partial file is left and ``path`` keeps its previous content."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=suffix)
    os.close(fd)
    try:
        write(tmp)
        fsync_file(tmp)
        os.replace(tmp, path)
        fsync_folder(path.parent)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return path


def atomic_write_text(path, text: str) -> Path:
    """:func:`atomic_write` of a UTF-8 text."""
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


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
