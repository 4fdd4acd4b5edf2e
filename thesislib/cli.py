"""Command line for long runs: ``python -m thesislib ...``.

    python -m thesislib scale                       # print the current THESISLIB_SCALE
    python -m thesislib poms --env kicker --seed 0 --out runs/kicker-poms-0 --loops 50 --workers 2
    python -m thesislib poms --out runs/kicker-poms-0 --resume           # continue a killed run
    python -m thesislib poms --env walker --scheduler tcp://host:8786 ...  # evaluate on a Dask cluster
    python -m thesislib chapter5 --scale full --out runs/full            # print chapter 5's runs, one per line
    python -m thesislib chapter5 --scale full --out runs/full --run --workers 2   # or run them all here
    THESISLIB_RUNS=runs/full make book                                   # notebook 04 plots those runs

Every run writes a checkpoint after each loop into ``--out`` (see
:mod:`thesislib.qd.poms_loop`); ``--resume`` continues from it. Methods:
``poms`` (Jacobian-scaled latent mutation, region mixing), ``poms-pca`` (PCA
instead of the AE), ``poms-no-jacobian`` (latent noise scaled by the codes'
spread), and the baselines ``mape-iso``, ``mape-isolinedd``, ``dde``,
``ps-uniform`` and ``ps-glorot`` (``--method``, the subcommand keeps its name).
Defaults follow the thesis' Table 5.1 for the environment; ``--scale``
shrinks the budget (``smoke``, ``book``) or keeps the thesis' (``full``).

``chapter5`` lists the runs behind notebook 04 (:func:`thesislib.qd.experiment.chapter5_jobs`) as
``poms`` command lines, each with its own folder (:func:`thesislib.qd.runs.run_name`), ready for a
cluster's job array or GNU parallel; with ``--run`` it runs them one after another, resuming any
that a previous call left unfinished and skipping finished ones.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from . import scale as _scale

METHODS = ("poms", "poms-pca", "poms-no-jacobian", "mape-iso", "mape-isolinedd", "dde", "ps-uniform", "ps-glorot")


def _config(args):
    from .qd.experiment import search_budget, search_config

    budget = search_budget(_scale.validate(args.scale, "--scale"))
    overrides = {"scaling": args.scaling} if args.method != "poms-no-jacobian" else {}
    if args.latent:
        overrides["latent"] = args.latent
    if args.sigma:
        overrides["sigma"] = args.sigma
    if args.torch_threads != 1:
        overrides["torch_threads"] = args.torch_threads
    config = search_config(args.env, args.method, args.seed, budget, mixing=args.mixing, **overrides)
    return config, args.loops or budget.loops


@contextlib.contextmanager
def _executor(args):
    """The evaluation executor of ``--scheduler`` / ``--workers`` (None: serial), closed on exit."""
    if args.scheduler:
        from distributed import Client

        executor = Client(args.scheduler)
    elif args.workers and args.workers > 1:
        from .qd.experiment import process_pool

        executor = process_pool(args.workers)  # spawn: forking after torch ran can deadlock the workers
    else:
        executor = None
    try:
        yield executor
    finally:
        if executor is not None:
            (executor.close if hasattr(executor, "close") else executor.shutdown)()


def cmd_poms(args) -> int:
    from .qd.poms_loop import CheckpointError, PoMS

    out = Path(args.out)
    try:
        if not args.resume:
            config, loops = _config(args)
            if (out / "state.json").exists():
                print(f"thesislib: {out} already holds a checkpoint; use --resume to continue it", file=sys.stderr)
                return 2
        with _executor(args) as executor:
            if args.resume:
                run = PoMS.resume(out, executor)
                loops = args.loops or run.target_loops
            else:
                run = PoMS(config, executor)
                run.meta["scale"] = args.scale
            run.run(loops, checkpoint_dir=out, progress=True)
    except (CheckpointError, ValueError) as err:
        print(f"thesislib: {err}", file=sys.stderr)
        return 2
    last = run.log[-1]
    print(f"{run.config.method} on {run.config.env}: {last['evaluations']} evaluations, {last['size']} cells "
          f"({100 * last['coverage']:.2f} %), checkpoint in {out}")
    return 0


def _command_line(config, scale: str, folder: Path) -> str:
    parts = ["python -m thesislib poms", f"--method {config.method}", f"--env {config.env}", f"--seed {config.seed}",
             f"--scale {scale}"]
    if config.operator == "poms" and config.mixing != "region":
        parts.append(f"--mixing {config.mixing}")
    parts.append(f"--out {folder}")
    return " ".join(parts)


def cmd_chapter5(args) -> int:
    from .qd.experiment import chapter5_jobs, chapter5_plan, search_budget
    from .qd.poms_loop import CheckpointError, PoMS
    from .qd.runs import run_name

    scale = _scale.validate(args.scale, "--scale")
    if args.seeds is not None and args.seeds < 1:
        print(f"thesislib: --seeds must be a positive integer; got {args.seeds}", file=sys.stderr)
        return 2
    jobs = chapter5_jobs(search_budget(scale), chapter5_plan(scale, seeds=args.seeds))
    root = Path(args.out)
    if not args.run:
        for config, _ in jobs:
            print(_command_line(config, scale, root / run_name(config)))
        return 0
    try:
        with _executor(args) as executor:
            for k, (config, loops) in enumerate(jobs, 1):
                folder = root / run_name(config)
                if (folder / "state.json").exists():
                    run = PoMS.resume(folder, executor, expect=config)
                    if run.config != config:
                        raise CheckpointError(f"{folder} holds a run with another configuration than chapter 5's "
                                              f"at {scale} scale; move it away or use another --out")
                else:
                    run = PoMS(config, executor)
                    run.meta["scale"] = scale
                if run.loop < loops:
                    run.run(loops, checkpoint_dir=folder, progress=True)
                print(f"[{k}/{len(jobs)}] {run_name(config)}: {run.log[-1]['evaluations']} evaluations, "
                      f"{100 * run.log[-1]['coverage']:.2f} % coverage", flush=True)
    except (CheckpointError, ValueError) as err:
        print(f"thesislib: {err}", file=sys.stderr)
        return 2
    return 0


def _add_executor_args(p) -> None:
    p.add_argument("--workers", type=int, default=1, help="process-pool workers for the evaluations")
    p.add_argument("--scheduler", default=None, help="a Dask scheduler address (instead of --workers)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m thesislib", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("scale", help="print the current THESISLIB_SCALE")
    p = sub.add_parser("poms", help="run (or resume) a PoMS variant with checkpoints")
    p.add_argument("--method", choices=METHODS, default="poms")
    p.add_argument("--env", default="kicker", help="environment name (see thesislib.envs.registry)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scale", default=None, help="smoke, book or full (default: THESISLIB_SCALE)")
    p.add_argument("--loops", type=int, default=None, help="total loops (default: the scale's)")
    p.add_argument("--latent", type=int, default=None)
    p.add_argument("--sigma", type=float, default=None)
    p.add_argument("--scaling", choices=("pinv", "transpose"), default="pinv")
    p.add_argument("--mixing", choices=("none", "fixed", "ucb", "improvement", "region"), default="region")
    p.add_argument("--torch-threads", type=int, default=1,
                   help="torch threads for AE training and Jacobians (part of the run's identity: results "
                        "depend on it; default 1, the book's)")
    _add_executor_args(p)
    p.add_argument("--out", required=True, help="results and checkpoint folder")
    p.add_argument("--resume", action="store_true", help="continue the checkpoint in --out")
    c = sub.add_parser("chapter5", help="list (or run) the runs behind notebook 04 at a scale")
    c.add_argument("--scale", default=None, help="smoke, book or full (default: THESISLIB_SCALE)")
    c.add_argument("--seeds", type=int, default=None, help="seeds of the main comparison (default: the scale's)")
    c.add_argument("--out", required=True, help="runs folder (one sub-folder per run)")
    c.add_argument("--run", action="store_true", help="run them here, one after another, instead of printing")
    _add_executor_args(c)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    if args.command == "scale":
        return _scale.main()
    if args.scale is None:
        try:
            args.scale = _scale.current()
        except _scale.ScaleError as err:
            print(f"thesislib: {err}", file=sys.stderr)
            return 2
    return cmd_chapter5(args) if args.command == "chapter5" else cmd_poms(args)


if __name__ == "__main__":
    sys.exit(main())
