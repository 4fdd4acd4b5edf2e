"""Rollout throughput of the chapter 4-5 environments, and parallel speed-up, in one run.

1. Steps per second of Bipedal-Walker episodes through ``thesislib.evaluate``
   (MLP policy, descriptor and fitness bookkeeping included) against gymnasium's
   ``BipedalWalker-v3`` stepped directly with the same policies (its 24-value
   observation feeds the same MLP, the two absolute-position inputs set to 0),
   each episode capped at the length it had in ours, so both amortise resets alike.
2. Episodes per second for each of the four environments (in process).
3. Speed-up of 2 workers over 1 with a process pool and with a Dask LocalCluster.

    .venv/bin/python benchmarks/rollout_throughput.py [--policies 60]
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import time

import gymnasium as gym
import numpy as np

from thesislib.envs.registry import env_info
from thesislib.evaluate import evaluate
from thesislib.policies import init_uniform
from thesislib.seeding import make_rng


def gym_walker_steps(params: np.ndarray, lengths: np.ndarray) -> int:
    """Step gymnasium's walker with each policy for (at most) the length our episode had."""
    info = env_info("walker")
    spec = info.policy
    env = gym.make("BipedalWalker-v3").unwrapped
    steps = 0
    for p, n in zip(params, lengths):
        layers = spec.unflatten(p)
        obs, _ = env.reset(seed=100)
        for _ in range(int(n)):
            a = spec.act(layers, np.concatenate([obs, (0.0, 0.0)]))
            obs, _, terminated, truncated, _ = env.step(a)
            steps += 1
            if terminated or truncated:
                break
    return steps


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policies", type=int, default=60)
    args = parser.parse_args()
    rng = make_rng(0, "benchmark-rollouts")

    walker = env_info("walker")
    P = init_uniform(walker.policy, args.policies, rng)
    ours, t_ours = timed(lambda: evaluate("walker", P))
    steps_ours = int(ours.lengths.sum())
    steps_gym, t_gym = timed(lambda: gym_walker_steps(P, ours.lengths))
    print(f"Walker: ours {steps_ours / t_ours:,.0f} steps/s ({steps_ours} steps), gymnasium BipedalWalker-v3 "
          f"{steps_gym / t_gym:,.0f} steps/s ({steps_gym} steps): ratio {(steps_ours / t_ours) / (steps_gym / t_gym):.2f}")

    for name in ("walker", "kicker", "striker2d", "panda"):
        info = env_info(name)
        Q = init_uniform(info.policy, args.policies, rng)
        evaluate(name, Q[:2])  # build the environment outside the timing
        batch, t = timed(lambda: evaluate(name, Q))
        print(f"{name:>10}: {len(Q) / t:7.1f} episodes/s, mean length {batch.lengths.mean():.0f} steps")

    name = "kicker"
    Q = init_uniform(env_info(name).policy, 4 * args.policies, rng)
    with cf.ProcessPoolExecutor(1) as one, cf.ProcessPoolExecutor(2) as two:
        evaluate(name, Q[:4], executor=one), evaluate(name, Q[:4], executor=two)  # warm the workers
        _, t1 = timed(lambda: evaluate(name, Q, executor=one))
        _, t2 = timed(lambda: evaluate(name, Q, executor=two))
    print(f"process pool, {len(Q)} {name} episodes: 2 workers {t1 / t2:.2f}x faster than 1")
    from distributed import Client, LocalCluster

    times = {}
    for n in (1, 2):
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
                Client(cluster) as client:
            evaluate(name, Q[:4], executor=client)
            _, times[n] = timed(lambda: evaluate(name, Q, executor=client, chunksize=max(1, len(Q) // (4 * n))))
    print(f"dask LocalCluster, {len(Q)} {name} episodes: 2 workers {times[1] / times[2]:.2f}x faster than 1")


if __name__ == "__main__":
    main()
