"""Provenance of a runs folder and of the results files made from it, for both chapters' studies.

A long run (``python -m thesislib chapter5 ... --run``, ``chapter4 ... --run``) records how its
folder was made in ``provenance.json``: the exact command lines, the commit, the dates, the machine
(and what decides the bits: :func:`machine`) and the wall time of every call. A call is on record
from its start, renewed every minute (:class:`Call`, a heartbeat thread under a file lock), so that
one killed without warning still says when it ran. Each chapter's summary files
(:mod:`thesislib.qd.io.precomputed` for chapter 5, :mod:`thesislib.qd.studies.chapter4_files` for
chapter 4) carry that record and check it here: :func:`check_provenance`, :func:`load_checked`,
:func:`folder_provenance`; :func:`union_of_calls` joins the records of a study made in parts.
"""

from __future__ import annotations

import datetime as _dt
import fcntl
import json
import os
import platform
import re
import shlex
import subprocess
import threading
import time
import uuid
from pathlib import Path

import numpy as np
import torch

from ... import dispatch
from ...files import atomic_write_text
from ...interrupts import Interrupted
from ...paths import REPO_ROOT

__all__ = ["PROVENANCE", "FORMAT", "PrecomputedError", "machine", "settings_differ", "commit", "Call", "CALL_STATES",
           "HEARTBEAT_SECONDS", "heartbeat_seconds", "record_call", "wall_seconds", "check_provenance",
           "load_checked", "shown_command", "CALLS_COLUMNS", "calls_rows", "folder_provenance", "union_of_calls",
           "numeric_settings", "merged_provenance"]


PROVENANCE = "provenance.json"


#: the format of a ``provenance.json`` (and of the first chapter-5 summary files)
FORMAT = 1


_CALL_KEYS = {"command": str, "commit": str, "started": str, "finished": str, "wall_seconds": float,
              "machine": dict, "runs_done": int, "runs_failed": int}


class PrecomputedError(ValueError):
    """A precomputed results file or runs folder that is incomplete or lacks its provenance."""


def machine() -> dict:
    """What the runs ran on: host, CPU count, OS and the versions that shape the numbers, and what
    decides the bits (:func:`thesislib.dispatch.provenance`: CPU model and flags, the numeric pins
    and what each library ran, library versions, their fingerprint)."""
    return {"host": platform.node(), "cpus": os.cpu_count(), "platform": platform.platform(),
            "python": platform.python_version(), "numpy": np.__version__, "torch": torch.__version__,
            **dispatch.provenance()}


def settings_differ(provenance: dict) -> str | None:
    """One sentence saying how the numeric settings of a file's calls differ from this process'
    (None when every call ran the pinned settings that hold here, with the same library versions,
    so that rerunning it here gives its numbers)."""
    here_pins, here_problems, here_versions = dispatch.PINS if dispatch.enabled() else {}, dispatch.problems(), \
        dispatch.versions()
    notes = []
    for i, call in enumerate(provenance.get("calls", [])):
        m, name = call.get("machine", {}), f"call {i} ({str(call.get('commit', '?'))[:7]})"
        if "dispatch" not in m:
            notes.append(f"{name} recorded no numeric settings: it ran before the pins of thesislib.dispatch, "
                         "so its numbers follow its CPU's own code paths")
            continue
        why = list(m.get("problems") or [])
        if m["dispatch"].get("pins") != here_pins:
            why.append("other pins")
        why += [f"{k} {m['versions'].get(k)} there, {v} here" for k, v in here_versions.items()
                if m.get("versions", {}).get(k) != v]
        if why:
            notes.append(f"{name} ran other numeric settings ({'; '.join(why)})")
    if here_problems:
        notes.append(f"this process does not run the pinned code ({'; '.join(here_problems)})")
    return None if not notes else "; ".join(notes) + ". Rerunning it here gives other numbers."


def numeric_settings(calls: list[dict]) -> set[str]:
    """What decides the bits in each of ``calls`` (the numeric pins, what they could not hold, the library
    versions; :func:`machine`), one JSON text per distinct setting."""
    out = set()
    for c in calls:
        m = c.get("machine", {})
        out.add(json.dumps({"pins": m.get("dispatch", {}).get("pins"), "problems": m.get("problems"),
                            "versions": m.get("versions")}, sort_keys=True))
    return out


def merged_provenance(old: dict, new: dict, where, what: str) -> dict:
    """The provenance of a study made in parts: the file ``where``'s (``old``) and a new part's (``new``),
    the plan's record as the new part's, the calls of both (:func:`union_of_calls`). Both parts must have
    run the same numeric settings (:func:`numeric_settings`), else their ``what`` (collections, runs) could
    differ in the last bits: a :class:`PrecomputedError` says so."""
    theirs, mine = numeric_settings(old["calls"]), numeric_settings(new["calls"])
    if theirs != mine:
        raise PrecomputedError(f"this runs folder's calls ran other numeric settings than {where}'s ({sorted(mine)} "
                               f"against {sorted(theirs)}): their {what} could differ in the last bits, so they "
                               "are not merged into one study; make the part again under the file's settings "
                               "(thesislib.dispatch)")
    calls = union_of_calls(old["calls"], new["calls"])
    return {**old, **{k: v for k, v in new.items() if k != "calls"}, "calls": calls}


def commit(repo: Path | None = None) -> str:
    """The git commit of the code that runs (``"unknown"`` outside a git checkout), ``+dirty`` if modified."""
    repo = REPO_ROOT if repo is None else repo
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True, timeout=10)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=repo,
                               capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    if head.returncode != 0:
        return "unknown"
    return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


#: seconds between two renewals of a running call's record (``THESISLIB_HEARTBEAT`` overrides)
HEARTBEAT_SECONDS = 60.0


#: what a call's ``state`` says: still running, or killed without a word (its record ends at its last
#: heartbeat); ended normally; stopped by a signal it caught (checkpointed); ended by an error
#: (an unreachable scheduler, a crash outside the runs, which count their own failures)
CALL_STATES = ("running", "done", "interrupted", "failed")


def heartbeat_seconds() -> float:
    """The heartbeat interval: ``THESISLIB_HEARTBEAT`` (seconds, a positive number) or :data:`HEARTBEAT_SECONDS`."""
    raw = os.environ.get("THESISLIB_HEARTBEAT")
    if raw is None or raw == "":
        return HEARTBEAT_SECONDS
    try:
        value = float(raw)
    except ValueError:
        value = float("nan")
    if not (value > 0 and np.isfinite(value)):
        raise ValueError(f"THESISLIB_HEARTBEAT must be a positive number of seconds; got {raw!r}")
    return value


class Call:
    """One call of ``chapter5 --run`` or ``chapter4 --run`` (its arguments ``argv``), on record in
    ``folder/provenance.json`` from its start on.

    :meth:`open` (or entering it as a context manager, which closes it by how the block ended) appends
    its record with ``state`` "running"; a daemon thread then renews the record's
    ``finished``, ``wall_seconds`` and run counts every :func:`heartbeat_seconds` (a heartbeat), and
    :meth:`close` writes the last ones with state "done", "interrupted" or "failed". A call that is killed without
    a chance to say so (SIGKILL, a machine taken away) keeps state "running": its record then ends at its
    last heartbeat, at most one interval early, and still counts in :func:`wall_seconds`.
    ``progress()`` gives ``(runs_done, runs_failed)`` so far; ``code_commit``: :func:`commit` when the
    call started (the code its runs import)."""

    def __init__(self, folder, argv: list[str], started: _dt.datetime, progress, extra: dict | None = None,
                 code_commit: str | None = None):
        self.folder, self.argv, self.started, self.progress = Path(folder), list(argv), started, progress
        self.extra, self.code_commit = extra, code_commit if code_commit is not None else commit()
        self.every = heartbeat_seconds()  # checked before the call is on record
        self.id = uuid.uuid4().hex[:16]
        self._machine = machine()
        self._t0 = time.perf_counter()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def open(self) -> "Call":
        self._write("running")
        self._thread = threading.Thread(target=self._beat, args=(self.every,), name="thesislib-heartbeat",
                                        daemon=True)
        self._thread.start()
        return self

    def __enter__(self) -> "Call":
        return self.open()

    def __exit__(self, kind, err, tb) -> bool:
        """Closed by how the block ended: "done", "interrupted" (:class:`~thesislib.interrupts.Interrupted`)
        or "failed" (any other exception, which goes on)."""
        self.close("done" if kind is None else "interrupted" if issubclass(kind, Interrupted) else "failed")
        return False

    def _beat(self, every: float) -> None:
        while not self._stop.wait(every):
            try:
                self._write("running")
            except (OSError, ValueError):  # a full disk, a vanished folder or a damaged file must not stop
                pass  # the runs; the call's end tries again (and says what is wrong)

    def close(self, state: str = "done") -> Path:
        if state not in CALL_STATES[1:]:
            raise ValueError(f"a call closes as one of {CALL_STATES[1:]}; got {state!r}")
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        return self._write(state)

    def _write(self, state: str, wall_seconds: float | None = None) -> Path:
        """Put the call on record as ``state``; ``wall_seconds`` defaults to the time since it was made."""
        done, failed = self.progress()
        if wall_seconds is None:
            wall_seconds = time.perf_counter() - self._t0
        record = {"id": self.id, "state": state, "command": "python -m thesislib " + shlex.join(self.argv),
                  "commit": self.code_commit, "started": self.started.isoformat(timespec="seconds"),
                  "finished": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                  "wall_seconds": round(float(wall_seconds), 1), "machine": self._machine,
                  "runs_done": int(done), "runs_failed": int(failed), **({"plan": self.extra} if self.extra else {})}
        self.folder.mkdir(parents=True, exist_ok=True)
        with open(self.folder / (PROVENANCE + ".lock"), "w") as lock:  # calls into one folder: one at a time
            fcntl.flock(lock, fcntl.LOCK_EX)
            path = self.folder / PROVENANCE
            data = json.loads(path.read_text(encoding="utf-8")) if path.exists() else {"format": FORMAT, "calls": []}
            data.update(self.extra or {})
            mine = [i for i, c in enumerate(data["calls"]) if c.get("id") == self.id]
            if mine:
                data["calls"][mine[0]] = record
            else:
                data["calls"].append(record)
            atomic_write_text(path, json.dumps(data, indent=1))
        return path


def record_call(folder, argv: list[str], started: _dt.datetime, wall_seconds: float, runs_done: int,
                runs_failed: int, extra: dict | None = None, code_commit: str | None = None) -> Path:
    """Append one finished call (state "done") to ``folder/provenance.json`` at once, ``wall_seconds`` as
    given (what :class:`Call` does from a call's start on, for a call already over)."""
    call = Call(folder, argv, started, lambda: (runs_done, runs_failed), extra, code_commit)
    return call._write("done", wall_seconds)


def wall_seconds(calls: list[dict]) -> float:
    """The wall time the recorded ``calls`` took together: the length of the union of their
    ``[started, finished]`` intervals (calls that ran at the same time, as two collections on two cores
    do, count once; the gaps between sessions not at all). Whole seconds, as the records give them."""
    spans = sorted((_dt.datetime.fromisoformat(c["started"]), _dt.datetime.fromisoformat(c["finished"]))
                   for c in calls)
    total, end = 0.0, None
    for a, b in spans:
        if end is None or a > end:
            total += (b - a).total_seconds()
            end = b
        elif b > end:
            total += (b - end).total_seconds()
            end = b
    return total


def check_provenance(provenance, where, command: str = "chapter5") -> None:
    """A :class:`PrecomputedError` naming what is wrong if ``provenance`` (read from ``where``) is not a
    record of ``python -m thesislib <command>`` calls in :data:`FORMAT` (both chapters' files)."""
    if not isinstance(provenance, dict) or provenance.get("format") != FORMAT:
        raise PrecomputedError(f"{where}: provenance format "
                               f"{provenance.get('format') if isinstance(provenance, dict) else None!r}, "
                               f"expected {FORMAT}")
    calls = provenance.get("calls")
    if not isinstance(calls, list) or not calls:
        raise PrecomputedError(f"{where}: the provenance records no call of `{command} --run`")
    for i, call in enumerate(calls):
        for key, kind in _CALL_KEYS.items():
            if not isinstance(call.get(key), kind if kind is not float else (int, float)):
                raise PrecomputedError(f"{where}: call {i} of the provenance lacks {key!r} ({kind.__name__})")
        if call.get("state", "done") not in CALL_STATES:
            raise PrecomputedError(f"{where}: call {i} of the provenance has state {call['state']!r}; "
                                   f"allowed: {', '.join(CALL_STATES)}")
        if not call["command"].startswith(f"python -m thesislib {command}"):
            raise PrecomputedError(f"{where}: call {i} ran {call['command']!r}, not `python -m thesislib {command}`")


def load_checked(path: Path, fmt, command: str) -> dict:
    """A committed results file as a dict, after checking its format (``fmt``) and that its provenance
    records calls of ``python -m thesislib <command>``; a :class:`PrecomputedError` names what is wrong."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise PrecomputedError(f"{path} cannot be read ({type(err).__name__}: {err})") from None
    allowed = fmt if isinstance(fmt, tuple) else (fmt,)
    if not isinstance(data, dict) or data.get("format") not in allowed:
        raise PrecomputedError(f"{path}: format {data.get('format') if isinstance(data, dict) else None!r}, "
                               f"expected {' or '.join(map(repr, allowed))}")
    check_provenance(data.get("provenance"), path, command=command)
    return data


def shown_command(call: dict) -> str:
    """A recorded call's command as a reader is shown it: the runs folders of the machine that ran it
    (``--out`` of a run, ``--runs``) become ``RUNS``, so a page never prints another machine's paths
    (``--out`` naming the summary file, ``*.json``, stays)."""
    return re.sub(r"(--(?:out|runs))[ =](?!\S+\.json\b)\S+", r"\1 RUNS", call["command"])


#: the columns of :func:`calls_rows`
CALLS_COLUMNS = ("calls", "command", "commit", "started (UTC)", "finished (UTC)", "wall time", "machine")


def calls_rows(calls) -> list[tuple]:
    """A file's recorded calls as the rows of a table of :data:`CALLS_COLUMNS`, in the order given: one
    row per stretch of consecutive calls that share their command, commit and machine (the two callers of
    a study side by side, a study resumed with the same command), their numbers as ``"0"`` or ``"0–3"``.
    Each row shows the command as a reader is shown it (:func:`shown_command`), the commit's first 12
    digits, the first start and the last finish to the minute, the wall time in hours (the calls side by
    side counted once, :func:`wall_seconds`; two decimals below an hour) and the machine's host and CPUs.
    A study of many sessions keeps a table of a few rows."""
    rows, group = [], []

    def close():
        if not group:
            return
        first = group[0][1]
        number = f"{group[0][0]}" if len(group) == 1 else f"{group[0][0]}\u2013{group[-1][0]}"
        wall = first["wall_seconds"] if len(group) == 1 else wall_seconds([c for _, c in group])
        rows.append((number, shown_command(first), first["commit"][:12], _minute(first["started"]),
                     _minute(max(c["finished"] for _, c in group)),
                     f"{wall / 3600:.{2 if wall < 3600 else 1}f} h",
                     f"{first['machine']['host']}, {first['machine']['cpus']} CPUs"))
        group.clear()

    key = lambda c: (shown_command(c), c["commit"], c["machine"]["host"], c["machine"]["cpus"])  # noqa: E731
    for i, c in enumerate(calls):
        if group and key(group[-1][1]) != key(c):
            close()
        group.append((i, c))
    close()
    return rows


def _minute(stamp: str) -> str:
    """An ISO time stamp in UTC to the minute, ``2026-12-25 01:51``."""
    return _dt.datetime.fromisoformat(stamp).astimezone(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M")


def folder_provenance(runs_folder, command: str) -> dict:
    """The checked ``provenance.json`` of a runs folder made by ``python -m thesislib <command> --run``; a
    :class:`PrecomputedError` says how to make it when there is none."""
    path = Path(runs_folder) / PROVENANCE
    if not path.exists():
        raise PrecomputedError(f"{runs_folder} has no {PROVENANCE}: make the runs with "
                               f"`python -m thesislib {command} ... --run`, which records how they were made")
    provenance = json.loads(path.read_text(encoding="utf-8"))
    check_provenance(provenance, path, command=command)
    return provenance


def union_of_calls(old: list[dict], new: list[dict]) -> list[dict]:
    """The calls of two provenances, each once, by their start: a call with an ``id`` (on record from its
    start, renewed while it ran) is kept in its latest record (the later ``finished``), a call without one
    (recorded at its end only) where it is equal."""
    calls: list[dict] = []
    for c in [*old, *new]:
        same = [i for i, k in enumerate(calls) if (c.get("id") is not None and k.get("id") == c["id"]) or k == c]
        if not same:
            calls.append(c)
        elif c["finished"] > calls[same[0]]["finished"]:
            calls[same[0]] = c
    return sorted(calls, key=lambda c: c["started"])
