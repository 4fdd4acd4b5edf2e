"""Rollout throughput of the chapter 4-5 environments, side by side in one run.

1. Episodes per second on one core, compiled against lean against the gymnasium
   engine (the reference), with the same policies: U(-1, 1), Glorot, and the
   elites of a short MAP-Elites run (what the search actually evaluates: longer
   episodes, kicks, walking), and each set's ratios; a last line per task pools
   the sets (total episodes over total time). Rounds alternate the engines;
   each engine's best round counts, so a burst of load on a shared machine hits
   all alike. The compiled engine's MLP alone against numpy's is timed too.
2. Bipedal-Walker steps per second, compiled and lean engines against gymnasium's raw
   ``BipedalWalker-v3`` stepped directly with the same policies (its 24-value
   observation feeds the same MLP, the two absolute-position inputs set to 0).
   Like for like: every policy gets one reset and exactly as many steps on both
   sides (the length its lean episode had; gymnasium's walker is stepped on
   after it falls), so both sides amortise the same resets.
3. Where a lean Kicker episode's time goes (cProfile): Box2D's World.Step, the
   lidar ray casts, the policy, everything else; then, without the profiler,
   World.Step's share (what a loop around the wheel's physics could at most
   win), and the compiled engine's whole time against that Step time (below 1:
   its own Box2D steps faster than the wheel's binary, see
   thesislib/envs/build_compiled.py).
4. The evaluation engine's own cost: ``evaluate()`` in process against the bare
   episode calls it makes, and the bytes a worker sends back per episode with and
   without trajectories (what the search loops ask for: none).
5. Speed-up of 2 workers over 1 (compiled engine, Kicker, one search batch of
   200 policies), with a process pool and with a Dask LocalCluster; and one
   worker's Dask overhead: the whole batch against the process pool's, and the
   same chunk timed inside a Dask worker against inside a pool worker.

    .venv/bin/python benchmarks/rollout_throughput.py [--policies 40] [--batch 200] [--rounds 3] [--skip-parallel]
"""

from __future__ import annotations

import thesislib  # noqa: F401  (first: the numeric pins, before numpy loads its kernels)

# isort: split
import argparse
import concurrent.futures as cf
import cProfile
import inspect
import multiprocessing as mp
import os
import pstats
import time

import gymnasium as gym
import numpy as np

from thesislib.envs import compiled_box2d, lean_bipeds
from thesislib.envs.registry import env_info
from thesislib.evaluation import evaluate
from thesislib.policies import init_glorot, init_uniform
from thesislib.qd.core.emitters import IsoEmitter
from thesislib.qd.core.loop import MapElites
from thesislib.seeding import make_rng


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def best_of(rounds: int, fns: dict) -> dict:
    """Best wall time of each function over ``rounds`` alternating rounds."""
    best = {k: float("inf") for k in fns}
    for _ in range(rounds):
        for k, fn in fns.items():
            best[k] = min(best[k], timed(fn)[1])
    return best


def policy_sets(name: str, n: int, rng) -> dict[str, np.ndarray]:
    spec = env_info(name).policy
    sets = {"U(-1,1)": init_uniform(spec, n, rng), "Glorot": init_glorot(spec, n, rng)}
    if name != "panda":
        me = MapElites(name, IsoEmitter(0.1), "fitness", batch_size=100, n_init=200, seed=0)
        me.run(4)
        elites = me.archive.elites()["params"]
        sets["elites"] = elites[rng.permutation(len(elites))[:n]]
    return sets


ENGINES = ("compiled", "lean", "gymnasium")


def engines(args, rng) -> None:
    print(f"1. Episodes/s on one core, compiled vs lean vs gymnasium engine (best of {args.rounds} alternating rounds)")
    if not compiled_box2d.available():
        print(f"   (the compiled engine is not built here: {compiled_box2d.UNAVAILABLE}; it runs the lean engine)")
    for name in ("walker", "kicker", "striker2d", "panda"):
        total = {e: 0.0 for e in ENGINES}
        episodes = 0
        for label, P in policy_sets(name, args.policies, rng).items():
            fns = {e: (lambda e=e: evaluate(name, P, engine=e, trace=False)) for e in ENGINES}
            for e in ENGINES:  # build each engine's environment outside the timing
                evaluate(name, P[:2], engine=e)
            lengths = evaluate(name, P, trace=False).lengths
            t = best_of(args.rounds, fns)
            episodes += len(P)
            for e in ENGINES:
                total[e] += t[e]
            print(f"   {name:>9} {label:>8}: compiled {len(P) / t['compiled']:7.1f}, lean {len(P) / t['lean']:7.1f}, "
                  f"gymnasium {len(P) / t['gymnasium']:7.1f} ep/s: compiled/lean {t['lean'] / t['compiled']:.2f}x, "
                  f"lean/gymnasium {t['gymnasium'] / t['lean']:.2f}x  (mean length {lengths.mean():.0f} steps)")
        print(f"   {name:>9} all sets: compiled/lean {total['lean'] / total['compiled']:.2f}x, compiled/gymnasium "
              f"{total['gymnasium'] / total['compiled']:.2f}x ({episodes} episodes)")
    spec = env_info("kicker").policy
    layers = spec.unflatten(init_uniform(spec, 1, rng)[0])
    obs = rng.normal(size=spec.obs_dim)
    mlp, numpy_mlp = compiled_box2d.policy(spec, layers), lean_bipeds.forward(spec, layers)
    if type(mlp).__name__ == "Mlp":  # the compiled MLP over numpy's kernels (not the numpy fallback)
        t = best_of(args.rounds, {"compiled": lambda: [mlp(obs) for _ in range(5000)],
                                  "numpy": lambda: [numpy_mlp(obs) for _ in range(5000)]})
        print(f"   the Kicker's MLP, one forward pass: compiled (numpy's kernels) {t['compiled'] / 5 * 1e3:.2f} us, "
              f"numpy {t['numpy'] / 5 * 1e3:.2f} us: {t['numpy'] / t['compiled']:.2f}x")


def gym_walker_steps(params: np.ndarray, lengths: np.ndarray) -> int:
    """gymnasium's raw walker: per policy one reset and exactly ``lengths[i]`` steps."""
    spec = env_info("walker").policy
    env = gym.make("BipedalWalker-v3").unwrapped
    steps = 0
    for p, n in zip(params, lengths):
        layers = spec.unflatten(p)
        obs, _ = env.reset(seed=100)
        for _ in range(int(n)):
            obs, *_ = env.step(spec.act(layers, np.concatenate([obs, (0.0, 0.0)])))
            steps += 1
    return steps


def versus_gymnasium(args, rng) -> None:
    print("2. Walker steps/s, compiled and lean engines vs gymnasium's raw BipedalWalker-v3 (same policies, resets "
          "and steps)")
    spec = env_info("walker").policy
    for label, P in (("U(-1,1)", init_uniform(spec, args.policies, rng)),
                     ("Glorot", init_glorot(spec, args.policies, rng))):
        lengths = evaluate("walker", P, trace=False).lengths
        steps = int(lengths.sum())
        t = best_of(args.rounds, {"compiled": lambda: evaluate("walker", P, trace=False, engine="compiled"),
                                  "lean": lambda: evaluate("walker", P, trace=False, engine="lean"),
                                  "gym": lambda: gym_walker_steps(P, lengths)})
        print(f"   {label:>8}: compiled {steps / t['compiled']:8,.0f}, lean {steps / t['lean']:8,.0f}, "
              f"BipedalWalker-v3 {steps / t['gym']:8,.0f} steps/s ({steps} steps, {len(P)} resets each): "
              f"compiled {t['gym'] / t['compiled']:.2f}x, lean {t['gym'] / t['lean']:.2f}x")


def _chunk_seconds(name: str, params: np.ndarray, rounds: int) -> float:
    """Best time of one chunk measured inside the process that runs it (no scheduling, no transfer)."""
    from thesislib.evaluation.rollout import run_chunk

    info = env_info(name)
    run_chunk(info, params[:2], trace=False)
    return min(timed(lambda: run_chunk(info, params, trace=False))[1] for _ in range(rounds))


def parallel(args, rng) -> None:
    print("5. Two workers against one (compiled engine, Kicker; a search batch: U(-1,1), Glorot and elites)")
    name = "kicker"
    Q = np.concatenate(list(policy_sets(name, args.batch // 3 + 1, rng).values()))[: args.batch]
    ctx = mp.get_context("spawn")
    with cf.ProcessPoolExecutor(1, mp_context=ctx) as one, cf.ProcessPoolExecutor(2, mp_context=ctx) as two:
        evaluate(name, Q, executor=one), evaluate(name, Q, executor=two)  # warm the workers up
        t = best_of(args.rounds, {1: lambda: evaluate(name, Q, executor=one, trace=False),
                                  2: lambda: evaluate(name, Q, executor=two, trace=False)})
        inside_process = one.submit(_chunk_seconds, name, Q, args.rounds).result()
    print(f"   process pool, {len(Q)} episodes: 2 workers {t[1] / t[2]:.2f}x faster than 1")
    from distributed import Client, LocalCluster

    times = {}
    for n in (1, 2):
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
                Client(cluster) as client:
            evaluate(name, Q, executor=client)  # warm the workers up
            times[n] = best_of(args.rounds, {n: lambda: evaluate(name, Q, executor=client, trace=False)})[n]
            if n == 1:
                inside_dask = client.submit(_chunk_seconds, name, Q, args.rounds, pure=False).result()
    print(f"   dask LocalCluster, {len(Q)} episodes: 2 workers {times[1] / times[2]:.2f}x faster than 1")
    print(f"   one worker, Dask against the process pool: the whole batch {times[1] / t[1]:.2f}x the time; "
          f"the same chunk timed inside the worker {inside_dask / inside_process:.2f}x")


def profile_split(args, rng) -> None:
    print("3. Where a lean Kicker episode's time goes (cProfile, U(-1,1) and Glorot policies)")
    spec = env_info("kicker").policy
    P = np.concatenate([init_uniform(spec, args.policies, rng), init_glorot(spec, args.policies, rng)])
    evaluate("kicker", P[:2], engine="lean")
    prof = cProfile.Profile()
    prof.runcall(evaluate, "kicker", P, trace=False, engine="lean")
    stats = pstats.Stats(prof).stats
    total = sum(v[2] for v in stats.values())  # tottime summed = the profiled wall time

    def share(pred):
        return sum(v[2] for k, v in stats.items() if pred(k)) / total

    step = share(lambda k: k[2] == "<built-in method Box2D._Box2D.b2World_Step>")
    lidar = share(lambda k: k[2] in ("<built-in method Box2D._Box2D.b2World_RayCast>", "ReportFixture"))
    # the unrolled MLP is the lambda that lean_bipeds.forward returns (numpy's ufuncs count inside it)
    src, first = inspect.getsourcelines(lean_bipeds.forward)
    line = first + next(i for i, text in enumerate(src) if "return lambda obs: tanh" in text)
    policy = share(lambda k: k[0] == lean_bipeds.__file__ and k[1] == line)
    print(f"   World.Step {step:.0%}, lidar {lidar:.0%}, policy {policy:.0%}, "
          f"everything else {1 - step - lidar - policy:.0%}")
    # The compiled engine makes the same World.Step calls (on its own Box2D): time the wheel's in the lean engine
    # without a profiler (a perf_counter pair around each call), and set the compiled engine's time against them.
    real, spent = lean_bipeds._step, [0.0]

    def timed_step(*a):
        t0 = time.perf_counter()
        real(*a)
        spent[0] += time.perf_counter() - t0

    lean_bipeds._step = timed_step
    try:
        t_lean = timed(lambda: evaluate("kicker", P, trace=False, engine="lean"))[1]
    finally:
        lean_bipeds._step = real
    t = best_of(args.rounds, {"compiled": lambda: evaluate("kicker", P, trace=False, engine="compiled")})
    share = spent[0] / t_lean
    print(f"   unprofiled: the wheel's World.Step is {share:.0%} of the lean engine's time (a loop around it: at most "
          f"{1 / share:.2f}x); the compiled engine's whole episode takes "
          f"{t['compiled'] / spent[0]:.2f}x that Step time")


def engine_overhead(args, rng) -> None:
    import pickle

    from thesislib.envs.registry import make_env
    from thesislib.evaluation.rollout import run_chunk as _run_chunk

    print("4. The evaluation engine's own cost (Kicker, lean engine)")
    info = env_info("kicker")
    spec = info.policy
    P = np.concatenate([init_uniform(spec, args.policies, rng), init_glorot(spec, args.policies, rng)])
    env = make_env("kicker", "lean")  # the lean engine's bare episodes: what evaluate() adds is measured

    def bare():
        for p in P:
            env.episode(spec, spec.unflatten(p), False)

    t = best_of(args.rounds, {"bare": bare, "evaluate": lambda: evaluate("kicker", P, trace=False, engine="lean")})
    sizes = {tr: len(pickle.dumps(_run_chunk(info, P, "lean", tr))) / len(P) for tr in (True, False)}
    print(f"   evaluate() takes {t['evaluate'] / t['bare'] - 1:+.1%} over the bare episodes; a worker sends back "
          f"{sizes[True]:.0f} bytes per episode with trajectories, {sizes[False]:.0f} without "
          f"(the parameters it receives: {P[0].nbytes} bytes)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policies", type=int, default=40, help="policies per set (default 40)")
    parser.add_argument("--batch", type=int, default=200, help="policies per batch in part 5 (default 200, "
                        "the thesis' batch size)")
    parser.add_argument("--rounds", type=int, default=3, help="alternating timing rounds (default 3)")
    parser.add_argument("--skip-parallel", action="store_true", help="leave out the 2-worker speed-ups")
    args = parser.parse_args()
    rng = make_rng(0, "benchmark-rollouts")
    cpus = sorted(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpus[-1]})  # parts 1 to 4 on one core
    engines(args, rng)
    versus_gymnasium(args, rng)
    profile_split(args, rng)
    engine_overhead(args, rng)
    os.sched_setaffinity(0, set(cpus))
    if not args.skip_parallel:
        parallel(args, rng)


if __name__ == "__main__":
    main()
