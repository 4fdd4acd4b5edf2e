"""An estimate as the command line prints it: per environment and per study, evaluations and training."""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Estimate", "where"]


def _hours(seconds: float) -> str:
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

    @property
    def wall_seconds(self) -> float:
        return sum(r["evaluation_seconds"] + r["training_seconds"] for r in self.rows)

    def text(self) -> str:
        lines = [self.title, f"on {self.workers} {self.where}:"]
        for r in self.rows:
            lines.append(f"  {r['env']}: {r['evaluations']:,} evaluations in {r['runs']} runs; "
                         f"{r['rate']:.0f} evaluations per core-second here, x{r['speedup']:.2f} on {self.workers} -> "
                         f"{_hours(r['evaluation_seconds'])}; training {_hours(r['training_seconds'])} "
                         f"({r['trainings']} trainings, epoch cap {r['epochs']}"
                         + (f"; of it {_hours(r['mutation_seconds'])} of latent mutation"
                            if r.get("mutation_seconds") else "") + ")")
        evals = sum(r["evaluation_seconds"] for r in self.rows)
        trains = sum(r["training_seconds"] for r in self.rows)
        lines.append(f"  wall time: about {_hours(evals)} of evaluations, plus at most {_hours(trains)} of training "
                     f"and latent mutation (epochs and archive sizes as noted): {_hours(evals)} to "
                     f"{_hours(evals + trains)}")
        if len(self.studies) > 1:
            lines += [f"    study {name}: {_hours(e)} of evaluations + {_hours(t)} of training and mutation = "
                      f"{_hours(e + t)}" for name, e, t in self.studies]
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)


def where(dask: bool) -> str:
    return "Dask workers" if dask else "local cores (process pool)"
