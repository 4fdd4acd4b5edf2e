"""An estimate as the command line prints it: per environment and per study, evaluations and training."""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Estimate", "hours", "where"]


def hours(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    if seconds < 3 * 86400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} days"


@dataclass
class Estimate:
    """An estimate, by environment: evaluations, rate, evaluation and training seconds."""

    title: str
    workers: int
    where: str
    rows: list[dict] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    #: ``[(study, evaluation seconds, training seconds), ...]`` (chapter 5)
    studies: list[tuple[str, float, float]] = field(default_factory=list)
    #: the runs made so far, one line per method: their recorded core time beside the estimate's (chapter 5)
    check: list[str] = field(default_factory=list)
    #: ``(evaluation, training seconds)`` of what the runs made so far have still to do, if any were made
    left: tuple[float, float] | None = None
    #: ``(the plan, what is left or None)`` in one core's seconds, every run on one core (chapter 5: the
    #: study run as ``workers`` callers of ``--workers 1`` side by side)
    core_seconds: tuple[float, float | None] | None = None

    @property
    def wall_seconds(self) -> float:
        return sum(r["evaluation_seconds"] + r["training_seconds"] for r in self.rows)

    def text(self) -> str:
        lines = [self.title, f"on {self.workers} {self.where}:"]
        for r in self.rows:
            lines.append(f"  {r['env']}: {r['evaluations']:,} evaluations in {r['runs']} runs; "
                         f"{r['rate']:.0f} evaluations per core-second here, x{r['speedup']:.2f} on {self.workers} -> "
                         f"{hours(r['evaluation_seconds'])}; training {hours(r['training_seconds'])} "
                         f"({r['trainings']} trainings, epoch cap {r['epochs']}"
                         + (f"; of it {hours(r['mutation_seconds'])} of latent mutation"
                            if r.get("mutation_seconds") else "") + ")")
        evals = sum(r["evaluation_seconds"] for r in self.rows)
        trains = sum(r["training_seconds"] for r in self.rows)
        lines.append(f"  wall time: about {hours(evals)} of evaluations, plus at most {hours(trains)} of training "
                     f"and latent mutation (epochs and archive sizes as noted): {hours(evals)} to "
                     f"{hours(evals + trains)}")
        if len(self.studies) > 1:
            lines += [f"    study {name}: {hours(e)} of evaluations + {hours(t)} of training and mutation = "
                      f"{hours(e + t)}" for name, e, t in self.studies]
        if self.left is not None:
            lines.append(f"  left to do: about {hours(self.left[0])} of evaluations, plus at most "
                         f"{hours(self.left[1])} of training and latent mutation: {hours(self.left[0])} to "
                         f"{hours(sum(self.left))}")
        if self.core_seconds is not None and self.workers > 1 and self.where.startswith("local"):
            whole, rest = self.core_seconds
            lines.append(f"  or as {self.workers} callers of --workers 1 side by side (a run each, its model fits on "
                         f"its own core): at least {hours(whole / self.workers)}"
                         + (f", {hours(rest / self.workers)} of it left" if rest is not None else "")
                         + " (the runs' one-core times shared out; the last runs may leave a core idle)")
        if self.check:
            lines.append("  the runs made so far against this estimate (their recorded time is wall time, "
                         "shared with whatever else the machine ran then):")
            lines += [f"    {c}" for c in self.check]
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)


def where(dask: bool) -> str:
    return "Dask workers" if dask else "local cores (process pool)"
