"""What a late collection's mutants cost against the policies the estimate calibrates on, side by side.

``chapter4 --estimate`` and ``chapter5 --estimate`` time a search's first
policies (its random start and two batches of mutants,
``thesislib.qd.studies.estimate.calibrate._policies``). A long collection's mutants come
from elites that have been selected for hundreds of thousands of evaluations:
their episodes may be longer or shorter, so each evaluation costs more or less.
This script evaluates, serially and alternately (``--repeats`` rounds, best of
each), the calibration's policies and ``--n`` mutants of a finished collection's
elites (the collection's own isotropic mutation, its own archive), and prints
for both the evaluations per second, the mean episode length, and the ratios.

    .venv/bin/python benchmarks/late_policies.py /work/c4k/thousand/kicker-mixed/mape-iso-fitness/seed-0
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from thesislib.evaluation import evaluate
from thesislib.qd.io.checkpoints import resume
from thesislib.qd.studies.estimate.calibrate import _policies
from thesislib.seeding import make_rng


def timed(env: str, params: np.ndarray, repeats: int) -> tuple[float, float]:
    """``(evaluations per second, mean episode length)``, best of ``repeats`` serial runs."""
    best, lengths = float("inf"), None
    for _ in range(repeats):
        t = time.perf_counter()
        batch = evaluate(env, params, trace=False)
        best = min(best, time.perf_counter() - t)
        lengths = batch.lengths
    return len(params) / best, float(np.mean(lengths))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("collection", help="a checkpoint folder of a finished (or long) collection")
    ap.add_argument("--n", type=int, default=200, help="mutants of its elites to time (default 200)")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)

    run = resume(args.collection)
    env = run.info.name
    early = _policies(env)
    late, _ = run.emitter.ask(run.archive, args.n, make_rng(0, "benchmark", "late-policies"))
    evaluate(env, early[:4], trace=False)  # warm up
    rate_e, len_e = timed(env, early, args.repeats)
    rate_l, len_l = timed(env, late, args.repeats)
    print(f"{env}: collection at {run.evaluations:,} evaluations, {run.archive.size:,} elites")
    print(f"  calibration policies ({len(early)}): {rate_e:7.1f} evaluations/s, mean episode {len_e:7.1f} steps")
    print(f"  mutants of its elites ({len(late)}): {rate_l:7.1f} evaluations/s, mean episode {len_l:7.1f} steps")
    print(f"  ratio late/early: rate {rate_l / rate_e:.3f}, episode length {len_l / len_e:.3f}, "
          f"steps per second {(rate_l * len_l) / (rate_e * len_e):.3f}")


if __name__ == "__main__":
    main()
