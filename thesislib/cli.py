"""Command line for long runs: ``python -m thesislib ...``.

    python -m thesislib scale                       # print the current THESISLIB_SCALE
    python -m thesislib dispatch [--status]         # the numeric pins as KEY=VALUE (or what runs here, JSON)
    python -m thesislib poms --env kicker --seed 0 --out runs/kicker-poms-0 --loops 50 --workers 2
    python -m thesislib poms --out runs/kicker-poms-0 --resume           # continue a killed run
    python -m thesislib poms --env walker --scheduler tcp://host:8786 ...  # evaluate on a Dask cluster
    python -m thesislib chapter5 --scale full --out runs/full            # print chapter 5's runs, one per line
    python -m thesislib chapter5 --scale full --out runs/full --run --workers 2   # or run them all here
    python -m thesislib chapter5 --scale book --study core-kicker --budget-factor 5 --out runs/k5 --run
    python -m thesislib summarise --runs runs/k5 --out book/precomputed/kicker-5x.json   # commit this file
    THESISLIB_RUNS=runs/full make book                                   # notebook 04 plots those runs

Every run writes a checkpoint after each loop into ``--out`` (see
:mod:`thesislib.qd.checkpoints`); ``--resume`` continues from it. ``--method``
is one of :data:`thesislib.qd.methods.METHODS` (the subcommand keeps its name,
``poms``, for every method). The ``poms`` options are the fields of
:class:`thesislib.qd.config.RunConfig` and :class:`thesislib.manifold.TrainConfig`
(``--train-...``), with their documentation as help; an option left out takes
the scale's budget (``--scale``: ``smoke``, ``book`` or ``full``, the thesis')
or the method's default (Table 5.1 for the environment).

Faults: a lost process-pool worker is replaced and its chunks re-run
(:mod:`thesislib.pool`); Ctrl-C or SIGTERM stops a run at once, without
touching its last complete checkpoint, and prints the ``--resume`` command; a
checkpoint that cannot be written, or is damaged, is a one-line error naming
the file; an unreachable ``--scheduler`` is one after ``--connect-timeout``
seconds. ``chapter5 --run`` goes on past a run that fails, lists the failures
at the end (exit code 1), and a second call retries them.

``chapter5`` lists the runs behind notebook 04 (:func:`thesislib.qd.chapter5_plan.chapter5_jobs`) as
``poms`` command lines, each with its own folder (:func:`thesislib.qd.runs.run_name`), ready for a
cluster's job array or GNU parallel; with ``--run`` it runs them one after another, resuming any
that a previous call left unfinished and skipping finished ones.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import signal
import sys
import typing
from pathlib import Path

from . import scale as _scale

_REQUIRED = {"env": "kicker", "method": "poms", "seed": 0}  # RunConfig fields run_config takes positionally
_FROM_BUDGET = {"latent", "n_init", "batch_size", "iterations_per_loop", "train_lr", "train_max_epochs",
                "train_min_epochs", "train_window"}  # what the scale's SearchBudget sets


def _option_fields():
    """``[(option, dest, type, field), ...]``: the ``poms`` options, one per RunConfig / TrainConfig field."""
    from .manifold import TrainConfig
    from .qd.config import RunConfig

    out = []
    for cls, prefix in ((RunConfig, ""), (TrainConfig, "train_")):
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            if f.name == "train" or (cls is TrainConfig and f.name == "seed"):  # a run seeds its training per loop
                continue
            typ = hints[f.name]
            args = [a for a in typing.get_args(typ) if a is not type(None)]
            typ = args[0] if args else typ
            name = prefix + f.name
            out.append(("--" + name.replace("_", "-"), name, typ, f))
    return out


def _config(args):
    from .qd.chapter5_plan import run_config, search_budget

    budget = search_budget(_scale.validate(args.scale, "--scale"))
    given = {dest: getattr(args, dest) for _, dest, _, _ in _option_fields() if getattr(args, dest) is not None}
    train = {k[len("train_"):]: given.pop(k) for k in list(given) if k.startswith("train_")}
    required = {k: given.pop(k, default) for k, default in _REQUIRED.items()}
    config = run_config(required["env"], required["method"], required["seed"], budget, **given)
    if train:
        config = dataclasses.replace(config, train=dataclasses.replace(config.train, **train))
    return config, args.loops or budget.loops


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM during a run."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class SchedulerUnreachable(ValueError):
    """``--scheduler`` did not answer within ``--connect-timeout``."""


@contextlib.contextmanager
def _stop_on_signals():
    """SIGINT and SIGTERM raise :class:`Interrupted` in the main thread (the handlers are restored after).

    A signal the process was started ignoring (SIGINT for a background job of a script, say) stays ignored.
    """
    def stop(signum, frame):
        raise Interrupted(signum)

    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)
                if signal.getsignal(sig) is not signal.SIG_IGN}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


@contextlib.contextmanager
def _executor(args):
    """The evaluation executor of ``--scheduler`` / ``--workers`` (None: serial), closed on exit."""
    if args.scheduler:
        from distributed import Client

        try:
            executor = Client(args.scheduler, timeout=args.connect_timeout)
        except (OSError, TimeoutError) as err:
            raise SchedulerUnreachable(f"no Dask scheduler answered at {args.scheduler} within "
                                       f"{args.connect_timeout:g} s ({type(err).__name__})") from None
    elif args.workers and args.workers > 1:
        from .pool import process_pool

        executor = process_pool(args.workers)  # spawn, restarted if a worker dies (thesislib.pool)
    else:
        executor = None
    try:
        yield executor
    except BaseException:
        if executor is not None and not hasattr(executor, "close"):  # abandon the batch: cancel what is queued
            executor.shutdown(wait=True, cancel_futures=True)
            executor = None
        raise
    finally:
        if executor is not None:
            (executor.close if hasattr(executor, "close") else executor.shutdown)()


def _checkpoint_line(folder: Path) -> str:
    """Which loop the checkpoint in ``folder`` holds, as the user should read it."""
    from .qd.checkpoints import read_state

    try:
        state = read_state(folder / "state.json")
        return f"the checkpoint in {folder} holds loop {state['loop']} of {state['target_loops']}"
    except (ValueError, KeyError):  # CheckpointError is a ValueError
        return f"{folder} holds no checkpoint yet"


def cmd_poms(args) -> int:
    from .pool import WorkerLost
    from .qd.checkpoints import CheckpointError, resume
    from .qd.loop import MapElites

    if args.loops is not None and args.loops < 1:
        print(f"thesislib: --loops must be a positive integer (the total number of loops); got {args.loops}",
              file=sys.stderr)
        return 2
    out = Path(args.out)
    try:
        with _stop_on_signals():
            if not args.resume:
                config, loops = _config(args)
                if (out / "state.json").exists():
                    print(f"thesislib: {out} already holds a checkpoint; use --resume to continue it", file=sys.stderr)
                    return 2
            with _executor(args) as executor:
                if args.resume:
                    run = resume(out, executor)
                    loops = args.loops or run.target_loops
                else:
                    run = MapElites.from_config(config, executor)
                    run.meta["scale"] = args.scale
                run.run_loops(loops, checkpoint_dir=out, progress=True)
    except Interrupted as stop:
        print(f"\nthesislib: stopped by {stop}; {_checkpoint_line(out)}. Continue with:\n"
              f"  python -m thesislib poms --out {out} --resume", file=sys.stderr)
        return 128 + stop.signum
    except (CheckpointError, ValueError, WorkerLost) as err:
        print(f"thesislib: {err}", file=sys.stderr)
        return 2
    last = run.log[-1]
    print(f"{run.config.method} on {run.config.env}: {last.evaluations} evaluations, {last.size} cells "
          f"({100 * last.coverage:.2f} %), checkpoint in {out}")
    return 0


def _command_line(config, loops: int, scale: str, folder: Path) -> str:
    """The ``poms`` command line that makes ``config`` at ``scale``: the options that differ from the defaults."""
    from .qd.chapter5_plan import run_config, search_budget

    base = run_config(config.env, config.method, config.seed, search_budget(scale))
    parts = ["python -m thesislib poms", f"--method {config.method}", f"--env {config.env}", f"--seed {config.seed}",
             f"--scale {scale}", f"--loops {loops}"]
    for option, dest, _, _ in _option_fields():
        if dest in _REQUIRED:
            continue
        obj_new, obj_base, name = ((config.train, base.train, dest[len("train_"):]) if dest.startswith("train_")
                                   else (config, base, dest))
        if getattr(obj_new, name) != getattr(obj_base, name):
            parts.append(f"{option} {getattr(obj_new, name)}")
    parts.append(f"--out {folder}")
    return " ".join(parts)


def cmd_chapter5(args) -> int:
    import datetime as dt
    import time

    from .qd.chapter5_plan import chapter5_jobs, chapter5_plan, select
    from .qd.checkpoints import CheckpointError, one_line, resume
    from .qd.loop import MapElites
    from .qd.precomputed import record_call
    from .qd.runs import run_name

    scale = _scale.validate(args.scale, "--scale")
    if args.seeds is not None and args.seeds < 1:
        print(f"thesislib: --seeds must be a positive integer; got {args.seeds}", file=sys.stderr)
        return 2
    try:
        plan = select(chapter5_plan(scale, seeds=args.seeds), args.study, args.budget_factor)
    except ValueError as err:
        print(f"thesislib: {str(err).replace('budget_factor', '--budget-factor')}", file=sys.stderr)
        return 2
    jobs = chapter5_jobs(plan)
    root = Path(args.out)
    if not args.run:
        for config, loops in jobs:
            print(_command_line(config, loops, scale, root / run_name(config)))
        return 0
    failed: list[str] = []
    current = None
    started, t0, done = dt.datetime.now(dt.timezone.utc), time.perf_counter(), 0
    try:
        with _stop_on_signals(), _executor(args) as executor:
            for k, (config, loops) in enumerate(jobs, 1):
                folder = current = root / run_name(config)
                try:
                    if (folder / "state.json").exists():
                        run = resume(folder, executor, expect=config)
                        if run.config != config:
                            raise CheckpointError(f"{folder} holds a run with another configuration than chapter 5's "
                                                  f"at {scale} scale; move it away or use another --out")
                    else:
                        run = MapElites.from_config(config, executor)
                        run.meta["scale"] = scale
                    if run.loop < loops:
                        run.run_loops(loops, checkpoint_dir=folder, progress=True)
                except Exception as err:  # this run's own fault (WorkerLost included): record it, run the others
                    failed.append(f"{run_name(config)}: {one_line(err)}")
                    print(f"[{k}/{len(jobs)}] {run_name(config)}: FAILED ({one_line(err)})", file=sys.stderr, flush=True)
                    continue
                done += 1
                print(f"[{k}/{len(jobs)}] {run_name(config)}: {run.log[-1].evaluations} evaluations, "
                      f"{100 * run.log[-1].coverage:.2f} % coverage", flush=True)
    except Interrupted as stop:
        record_call(root, args.argv, started, time.perf_counter() - t0, done, len(failed), _plan_record(plan, args))
        print(f"\nthesislib: stopped by {stop} during {current.name if current else 'the start'}; "
              f"{_checkpoint_line(current) if current else 'no run started'}. Continue all runs with the same "
              f"command (finished runs are skipped, unfinished ones resumed).", file=sys.stderr)
        return 128 + stop.signum
    except ValueError as err:  # before any run: an unreachable scheduler, a bad option
        print(f"thesislib: {err}", file=sys.stderr)
        return 2
    record_call(root, args.argv, started, time.perf_counter() - t0, done, len(failed), _plan_record(plan, args))
    if failed:
        print(f"thesislib: {len(failed)} of {len(jobs)} runs failed (the others are done); run the same command "
              f"again to retry them:\n  " + "\n  ".join(failed), file=sys.stderr)
        return 1
    return 0


def _plan_record(plan, args) -> dict:
    """What ``provenance.json`` says about the plan a ``chapter5 --run`` call ran."""
    return {"scale": plan.scale, "studies": [st.name for st in plan.studies], "budget_factor": args.budget_factor,
            "seeds": plan.studies[0].seeds if plan.studies else 0}


def cmd_summarise(args) -> int:
    from .qd.precomputed import PrecomputedError, write
    from .qd.runs import RunsError

    try:
        out = write(args.runs, args.out)
    except (PrecomputedError, RunsError, ValueError) as err:
        print(f"thesislib: {err}", file=sys.stderr)
        return 2
    print(f"summaries of the runs in {args.runs} with their provenance: {out} ({out.stat().st_size / 1e6:.2f} MB)")
    return 0


def _add_executor_args(p) -> None:
    p.add_argument("--workers", type=int, default=1, help="process-pool workers for the evaluations")
    p.add_argument("--scheduler", default=None, help="a Dask scheduler address (instead of --workers)")
    p.add_argument("--connect-timeout", type=float, default=10.0,
                   help="seconds to wait for --scheduler before giving up (default 10)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m thesislib", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("scale", help="print the current THESISLIB_SCALE")
    d = sub.add_parser("dispatch", help="print the numeric pins as KEY=VALUE words, for `env $(...) command` "
                       "(see thesislib.dispatch)")
    d.add_argument("--status", action="store_true", help="print this machine's CPU, the settings each library "
                   "runs and any pin that does not hold, as JSON")
    p = sub.add_parser("poms", help="run (or resume) a chapter-5 method with checkpoints")
    for option, dest, typ, f in _option_fields():
        default = (f" (default: {_REQUIRED[dest]})" if dest in _REQUIRED
                   else " (default: the scale's budget)" if dest in _FROM_BUDGET else "")
        p.add_argument(option, dest=dest, type=typ, default=None, choices=f.metadata.get("choices"),
                       help=f.metadata["help"] + default)
    p.add_argument("--scale", default=None, help="smoke, book or full (default: THESISLIB_SCALE)")
    p.add_argument("--loops", type=int, default=None, help="total loops (default: the scale's)")
    _add_executor_args(p)
    p.add_argument("--out", required=True, help="results and checkpoint folder")
    p.add_argument("--resume", action="store_true", help="continue the checkpoint in --out")
    c = sub.add_parser("chapter5", help="list (or run) the runs behind notebook 04 at a scale")
    c.add_argument("--scale", default=None, help="smoke, book or full (default: THESISLIB_SCALE)")
    c.add_argument("--seeds", type=int, default=None, help="seeds of the main comparison (default: the scale's)")
    c.add_argument("--out", required=True, help="runs folder (one sub-folder per run)")
    c.add_argument("--run", action="store_true", help="run them here, one after another, instead of printing "
                   "(each call is recorded in --out/provenance.json: command, commit, dates, machine, wall time)")
    c.add_argument("--study", action="append", default=None,
                   help="only this study of the plan (repeatable; e.g. core-kicker, sweep)")
    c.add_argument("--budget-factor", type=int, default=1,
                   help="times as many iterations per loop as the scale gives (same loops and initial population)")
    _add_executor_args(c)
    s = sub.add_parser("summarise", help="write the summaries of a runs folder, with its provenance, to one JSON file")
    s.add_argument("--runs", required=True, help="a folder made by `chapter5 --run`")
    s.add_argument("--out", required=True, help="the JSON file to write (e.g. book/precomputed/<name>.json)")
    return parser


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    args.argv = argv
    if args.command == "scale":
        return _scale.main()
    if args.command == "dispatch":
        from . import dispatch

        return dispatch.main(["--status"] if args.status else [])
    if args.command == "summarise":
        return cmd_summarise(args)
    if args.scale is None:
        try:
            args.scale = _scale.current()
        except _scale.ScaleError as err:
            print(f"thesislib: {err}", file=sys.stderr)
            return 2
    return cmd_chapter5(args) if args.command == "chapter5" else cmd_poms(args)


if __name__ == "__main__":
    sys.exit(main())
