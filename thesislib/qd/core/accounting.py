"""Operator accounting: what each kind of child did in one iteration (issue 39).

An emitter names the kinds of children it makes (:attr:`Emitter.kind_names
<thesislib.qd.core.emitters.Emitter.kind_names>`: PoMS ``latent`` / ``parameter``,
DDE ``crossover`` / ``iso-line`` / ``iso``, MAPE-Iso ``iso``, ...) and says
after each :meth:`~thesislib.qd.core.emitters.Emitter.ask` which kind each child
was. :func:`count_by_kind` turns that and the archive's answer into one row of
counts per kind, which the loop stores in its :class:`~thesislib.qd.core.loop.LogEntry`
(``operators``). Counting reads arrays the run made anyway: it draws nothing
from any generator, so a run's archive is the same with or without it.

A row is ``{kind: [made, new, replaced, failed]}`` (the order of :data:`COUNTS`):

``made``      children of that kind in the batch
``new``       of them, those that filled an empty cell (``AddStatus.NEW``)
``replaced``  those that replaced an elite (``AddStatus.REPLACED``)
``failed``    those whose evaluation failed (a crashed simulator, a NaN policy)

Logs written before the counts existed have ``operators`` ``None``: unknown, not zero.
:func:`loop_rates` sums rows over each loop (the unit the thesis' mixing-ratio panels
smooth over).
"""

from __future__ import annotations

import numpy as np

from .archive import AddStatus

__all__ = ["COUNTS", "INITIAL", "count_by_kind", "loop_rates", "per_loop", "SUMMED", "AVERAGED"]

#: the counts of one kind, in the order a row stores them
COUNTS = ("made", "new", "replaced", "failed")
#: the kind of the initial batch's random policies (iteration 0)
INITIAL = "initial"


def count_by_kind(names: tuple[str, ...], kinds: np.ndarray, status: np.ndarray, ok: np.ndarray) -> dict:
    """One iteration's counts per kind.

    Args:
        names: the emitter's kind names; ``kinds`` indexes them.
        kinds: ``(B,)`` the kind of each child.
        status: ``(B,)`` the archive's :class:`~thesislib.qd.core.archive.AddStatus` values.
        ok: ``(B,)`` True where the evaluation succeeded.

    Returns:
        ``{name: [made, new, replaced, failed]}`` for every name (zeros for a kind not made).
    """
    kinds, status, ok = np.asarray(kinds), np.asarray(status), np.asarray(ok, dtype=bool)
    if not kinds.shape == status.shape == ok.shape:
        raise ValueError(f"kinds, status and ok must have one entry per child; got shapes {kinds.shape}, "
                         f"{status.shape}, {ok.shape}")
    if kinds.size and (kinds.min() < 0 or kinds.max() >= len(names)):
        raise ValueError(f"kinds must index the {len(names)} kind names {names}; "
                         f"got values {sorted(set(kinds.tolist()))}")
    out = {}
    for k, name in enumerate(names):
        mine = kinds == k
        out[name] = [int(mine.sum()), int((mine & (status == AddStatus.NEW)).sum()),
                     int((mine & (status == AddStatus.REPLACED)).sum()), int((mine & ~ok).sum())]
    return out


def loop_rates(log: list[dict]) -> list[dict] | None:
    """The counts of a run's log summed per loop, with each kind's rates, or ``None`` if the log has no
    counts (written before they existed).

    ``log``: the run's log entries as dicts (:meth:`LogEntry.to_dict`, or a summary's ``log``). Returns
    one dict per loop that made children (the initial batch left out), in loop order::

        {"loop", "evaluations" (at the loop's end), "kinds": {name: {"made", "new", "replaced", "failed",
         "new_rate" (new / made, NaN if none made), "share" (made / all made)}}}
    """
    rows = [e for e in log if e.get("iteration", 0) > 0]
    if not rows or any(e.get("operators") is None for e in rows):
        return None
    out: list[dict] = []
    for e in rows:
        if not out or out[-1]["loop"] != e["loop"]:
            out.append({"loop": int(e["loop"]), "evaluations": 0, "kinds": {}})
        loop = out[-1]
        loop["evaluations"] = int(e["evaluations"])
        for name, counts in e["operators"].items():
            acc = loop["kinds"].setdefault(name, dict.fromkeys(COUNTS, 0))
            for key, value in zip(COUNTS, counts):
                acc[key] += int(value)
    for loop in out:
        total = sum(k["made"] for k in loop["kinds"].values())
        for k in loop["kinds"].values():
            k["new_rate"] = k["new"] / k["made"] if k["made"] else float("nan")
            k["share"] = k["made"] / total if total else float("nan")
    return out


#: log fields that count events of an iteration: a loop's row holds their sum over its iterations
SUMMED = ("added", "replaced", "failed", "operators")
#: log fields that set an iteration's operators: a loop's row holds their mean over its iterations
AVERAGED = ("mixing_ratio",)


def per_loop(log: list[dict]) -> list[dict]:
    """A run's log at loop resolution: the initial batch's row (iteration 0) as it is, then one row per
    loop, with the archive after the loop's last iteration (``iteration``, ``evaluations``, ``size``,
    ``coverage``, the fitness fields: the last row's), the events of its iterations summed
    (:data:`SUMMED`; ``operators`` per kind, ``None`` if any row has none) and the mixing ratio averaged
    (:data:`AVERAGED`, NaN-aware). :func:`loop_rates` gives the same on it as on ``log``; a log already
    at loop resolution comes back equal."""
    out: list[dict] = [dict(e) for e in log if e.get("iteration", 0) == 0]
    groups: list[list[dict]] = []
    for e in log:
        if e.get("iteration", 0) == 0:
            continue
        if not groups or groups[-1][0]["loop"] != e["loop"]:
            groups.append([])
        groups[-1].append(e)
    for rows in groups:
        row = dict(rows[-1])
        for key in SUMMED:
            if key not in row:
                continue
            if key == "operators":
                if any(r[key] is None for r in rows):
                    row[key] = None
                    continue
                total: dict[str, list[int]] = {}
                for r in rows:
                    for name, counts in r[key].items():
                        acc = total.setdefault(name, [0] * len(counts))
                        total[name] = [a + int(c) for a, c in zip(acc, counts)]
                row[key] = total
            else:
                row[key] = int(sum(r[key] for r in rows))
        for key in AVERAGED:
            if key in row:
                values = np.array([r[key] for r in rows], dtype=np.float64)
                row[key] = float(np.nanmean(values)) if np.isfinite(values).any() else float("nan")
        out.append(row)
    return out
