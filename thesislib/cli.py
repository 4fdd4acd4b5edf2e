"""Command line for long runs: ``python -m thesislib ...``.

    python -m thesislib scale                       # print the current THESISLIB_SCALE
    python -m thesislib poms --env kicker --seed 0 --out runs/kicker-poms-0 --loops 50 --workers 2
    python -m thesislib poms --out runs/kicker-poms-0 --resume           # continue a killed run
    python -m thesislib poms --env walker --scheduler tcp://host:8786 ...  # evaluate on a Dask cluster

Every run writes a checkpoint after each loop into ``--out`` (see
:mod:`thesislib.qd.poms_loop`); ``--resume`` continues from it. Methods:
``poms`` (Jacobian-scaled latent mutation, region mixing), ``poms-pca`` (PCA
instead of the AE), ``poms-no-jacobian`` (latent noise scaled by the codes'
spread), and the baselines ``mape-iso``, ``mape-isolinedd``, ``dde``,
``ps-uniform`` and ``ps-glorot`` (``--method``, the subcommand keeps its name).
Defaults follow the thesis' Table 5.1 for the environment; ``--scale``
shrinks the budget (``smoke``, ``book``) or keeps the thesis' (``full``).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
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
    config = search_config(args.env, args.method, args.seed, budget, mixing=args.mixing, **overrides)
    return config, args.loops or budget.loops


def _executor(args):
    if args.scheduler:
        from distributed import Client

        return Client(args.scheduler)
    if args.workers and args.workers > 1:
        return cf.ProcessPoolExecutor(args.workers)
    return None


def cmd_poms(args) -> int:
    from .qd.poms_loop import CheckpointError, PoMS

    out = Path(args.out)
    executor = _executor(args)
    try:
        if args.resume:
            run = PoMS.resume(out, executor)
            loops = args.loops or run.target_loops
        else:
            config, loops = _config(args)
            if (out / "state.json").exists():
                print(f"thesislib: {out} already holds a checkpoint; use --resume to continue it", file=sys.stderr)
                return 2
            run = PoMS(config, executor)
        run.run(loops, checkpoint_dir=out, progress=True)
    except (CheckpointError, ValueError) as err:
        print(f"thesislib: {err}", file=sys.stderr)
        return 2
    finally:
        if executor is not None:
            (executor.close if hasattr(executor, "close") else executor.shutdown)()
    last = run.log[-1]
    print(f"{run.config.method} on {run.config.env}: {last['evaluations']} evaluations, {last['size']} cells "
          f"({100 * last['coverage']:.2f} %), checkpoint in {out}")
    return 0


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
    p.add_argument("--workers", type=int, default=1, help="process-pool workers for the evaluations")
    p.add_argument("--scheduler", default=None, help="a Dask scheduler address (instead of --workers)")
    p.add_argument("--out", required=True, help="results and checkpoint folder")
    p.add_argument("--resume", action="store_true", help="continue the checkpoint in --out")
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
    return cmd_poms(args)


if __name__ == "__main__":
    sys.exit(main())
