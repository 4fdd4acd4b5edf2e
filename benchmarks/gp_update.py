"""Per-trial model update of Informed Search: rank-one Cholesky append vs. a full recompute.

On the 2-link striker's 150 x 150 grid (22,500 points), after n = 50, 150 and
300 trials, time one more trial's update of the GP models (angle + distance
task GP and the uncertainty GP), the PIDF and the SIDF:

* rank-one:   IncrementalGP.add  (O(n^2 + n m))
* recompute:  IncrementalGP.recompute, factorising from scratch (O(n^3 + n^2 m))
* gpytorch:   gpytorch's exact GP prediction of mean and variance over the grid
              (in batches of 2048 points; gpytorch floors the noise at 1e-6, which
              is most of its difference to the other two)

All three run in this process, side by side; the script prints the time per
update, the speed-up of the rank-one path, and the largest absolute
difference between the paths' means and variances (float64).

    .venv/bin/python benchmarks/gp_update.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from thesislib.gp.incremental import IncrementalGP
from thesislib.gp.reference import gpytorch_posterior
from thesislib.informed import ParameterGrid, Penalisation, SearchConfig, normalise
from thesislib.seeding import make_rng


def _timed(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main() -> None:
    warnings.filterwarnings("ignore", message="Very small noise values")
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--resolution", type=int, default=150)
    args = parser.parse_args()

    grid = ParameterGrid.for_striker(2, args.resolution)
    cfg = SearchConfig(kernel="rq", sigma_l2=0.01, noise=1e-8)
    kernel = cfg.make_kernel(grid.dim)
    rng = make_rng(0, "benchmark-gp-update")
    order = rng.permutation(grid.size)[:301]
    targets = rng.normal(size=(301, 2))
    print(f"grid {grid.size} points, kernel {kernel!r}, best of {args.repeats}")
    print(f"{'n':>5} {'rank-one ms':>12} {'recompute ms':>13} {'gpytorch ms':>12} {'speed-up':>9} "
          f"{'x gpytorch':>10} {'max |diff| rank-one vs recompute':>34} {'vs gpytorch':>12}")
    for n in (50, 150, 300):
        task = IncrementalGP(kernel, grid.points, n_outputs=2, noise=cfg.noise)
        unc = IncrementalGP(kernel, grid.points, n_outputs=1, noise=cfg.noise)
        pidf = Penalisation(grid, cov=5.0)
        for i in range(n):
            task.add(grid.points[order[i]], targets[i])
            unc.add(grid.points[order[i]], (float(i % 2),))
            pidf.update(int(order[i]), failed=bool(i % 2))
        x_new, y_new = grid.points[order[n]], targets[n]
        snapshot = [(g.n, g.mean.copy(), g.var.copy()) for g in (task, unc)]

        def restore():
            for g, (n0, mean, var) in zip((task, unc), snapshot):
                g.n, g.mean, g.var = n0, mean.copy(), var.copy()

        def rank_one():
            restore()
            task.add(x_new, y_new)
            unc.add(x_new, (1.0,))
            g = pidf.gaussian(int(order[n]), np.full(grid.dim, pidf.cov))
            normalise(np.clip(pidf.raw - g, 0, 1) * normalise(unc.var))

        def recompute():
            restore()
            task.add(x_new, y_new)
            unc.add(x_new, (1.0,))
            task.recompute()
            unc.recompute()
            g = pidf.gaussian(int(order[n]), np.full(grid.dim, pidf.cov))
            normalise(np.clip(pidf.raw - g, 0, 1) * normalise(unc.var))

        t_fast = _timed(rank_one, args.repeats)
        fast_mean, fast_var = task.mean.copy(), task.var.copy()
        t_full = _timed(recompute, args.repeats)
        diff = max(np.abs(fast_mean - task.mean).max(), np.abs(fast_var - task.var).max())
        X, Y = task.X.copy(), task.Y.copy()

        def with_gpytorch():
            gpytorch_posterior(kernel, X, Y[:, 0], grid.points, noise=cfg.noise)

        t_gpt = _timed(with_gpytorch, args.repeats)
        g_mean, g_var = gpytorch_posterior(kernel, X, Y[:, 0], grid.points, noise=cfg.noise)
        diff_gpt = max(np.abs(fast_mean[:, 0] - g_mean).max(), np.abs(fast_var - g_var).max())
        print(f"{n:>5} {t_fast * 1e3:>12.2f} {t_full * 1e3:>13.1f} {t_gpt * 1e3:>12.1f} {t_full / t_fast:>8.1f}x "
              f"{t_gpt / t_fast:>9.1f}x {diff:>34.2e} {diff_gpt:>12.2e}")


if __name__ == "__main__":
    main()
