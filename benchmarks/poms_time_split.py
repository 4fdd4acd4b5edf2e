"""Where a PoMS run's time goes: environment rollouts against everything else, in one run.

Runs book-scale PoMS on the Bipedal-Kicker (chapter 5's budget: 600 random policies + 2 loops x 5
iterations x 200 children, AE retrained after each loop), two seeds side by side on a 2-worker
process pool (``thesislib.evaluation.pool.process_pool``), as chapter 5's notebook runs them, twice:

1. with ``torch_threads=1`` (the default of :class:`~thesislib.qd.methods.config.RunConfig`), and
2. with ``torch_threads=2``, one per core: torch's own default, which the notebook had before,
   where two runs training side by side oversubscribe the two cores.

It prints, per set-up, the share of each run's time that is not rollouts (AE training,
Jacobians, selection, archive updates; the design target is at most 1/4) and the wall-time ratio
of the two set-ups.

    .venv/bin/python benchmarks/poms_time_split.py [--env kicker] [--seeds 2]
"""

from __future__ import annotations

import argparse
import time

from thesislib.evaluation.pool import process_pool
from thesislib.qd.studies.chapter5 import run_config, run_searches, search_budget


def measure(jobs) -> tuple[float, list[dict]]:
    t = time.perf_counter()
    with process_pool(2) as pool:
        results = run_searches(jobs, executor=pool)
    return time.perf_counter() - t, results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="kicker")
    parser.add_argument("--seeds", type=int, default=2)
    args = parser.parse_args()
    budget = search_budget("book")
    print(f"PoMS on {args.env}, book scale ({budget.evaluations} evaluations per run), {args.seeds} runs on 2 workers")
    walls = {}
    for threads in (1, 2):
        name = f"torch_threads={threads}"
        jobs = [(run_config(args.env, "poms", s, budget, torch_threads=threads), budget.loops)
                for s in range(args.seeds)]
        wall, results = measure(jobs)
        walls[name] = wall
        shares = [r["timing"]["other"] / (r["timing"]["other"] + r["timing"]["rollouts"]) for r in results]
        print(f"  {name:<28}: not-rollout share per run " + ", ".join(f"{x:.0%}" for x in shares)
              + " (target <= 25 %)")
    a, b = walls.values()
    print(f"wall time, torch_threads=2 / torch_threads=1: {b / a:.2f}x")


if __name__ == "__main__":
    main()
