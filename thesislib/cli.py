"""Command line for long runs: ``python -m thesislib ...``, a thin layer over the studies.

    python -m thesislib scale                       # print the current THESISLIB_SCALE
    python -m thesislib dispatch [--status]         # the numeric pins as KEY=VALUE (or what runs here, JSON)
    python -m thesislib run --env kicker --seed 0 --out runs/kicker-poms-0 --loops 50 --workers 2
    python -m thesislib run --out runs/kicker-poms-0 --resume            # continue a killed run
    python -m thesislib run --env walker --scheduler tcp://host:8786 ...   # evaluate on a Dask cluster
    python -m thesislib chapter5 --scale full --out runs/full            # print chapter 5's runs, one per line
    python -m thesislib chapter5 --scale full --out runs/full --run --workers 2   # or run them all here
    python -m thesislib chapter5 --scale book --study core-kicker --budget-factor 5 --out runs/k5 --run
    python -m thesislib summarise --runs runs/k5 --out book/precomputed/kicker-5x.json   # commit this file
    python -m thesislib chapter4 --scale book --study large --out runs/c4       # chapter 4's collections
    python -m thesislib chapter4 --scale book --study large --out runs/c4 --run --workers 2
    python -m thesislib summarise --runs runs/c4 --out book/precomputed/chapter4/large.json
    python -m thesislib summarise --merge --runs runs/c4k --out book/precomputed/chapter4/thousand.json  # in parts
    python -m thesislib chapter5 --scale full --estimate --workers 16        # what a plan costs, before it runs
    THESISLIB_RUNS=runs/full make book                                   # chapter 5's notebook plots those runs

``run`` runs one chapter-5 run of any method (``--method``, one of
:data:`thesislib.qd.methods.registry.METHODS`; ``poms`` is the subcommand's old
name and still works) with a checkpoint after each loop into ``--out``
(:mod:`thesislib.qd.io.checkpoints`); ``--resume`` continues from it. Its options
are the fields of :class:`thesislib.qd.methods.config.RunConfig` and
:class:`thesislib.manifold.TrainConfig` (``--train-...``), with their
documentation as help; an option left out takes the scale's budget (``--scale``:
``smoke``, ``book`` or ``full``, the thesis') or the method's default (Table 5.1
for the environment).

The work is the studies' (:func:`thesislib.qd.studies.batch.start_or_resume`,
:class:`thesislib.qd.studies.batch.Batch`, :mod:`thesislib.qd.studies.chapter5`);
this module parses arguments, opens the executor (:mod:`thesislib.evaluation.executors`),
turns SIGINT / SIGTERM into a clean stop (:mod:`thesislib.interrupts`) and prints.

Faults: a lost process-pool worker is replaced and its chunks re-run
(:mod:`thesislib.evaluation.pool`); Ctrl-C or SIGTERM stops a run at once, without
touching its last complete checkpoint, and prints the ``--resume`` command; a
checkpoint that cannot be written, or is damaged, is a one-line error naming
the file; an unreachable ``--scheduler`` is one after ``--connect-timeout``
seconds. ``chapter5 --run`` goes on past a run that fails, lists the failures
at the end (exit code 1), and a second call retries them.

``chapter4`` does the same for chapter 4's notebook (:mod:`thesislib.qd.studies.chapter4`): one
``chapter4 --collection CONDITION/SEED --run`` command per collection (add condition x seed;
MAPE-Iso on the core loop with chapter 4's random streams, checkpointed; a study with a stop size
runs each collection until it holds that many elites), then the autoencoder studies on the finished collections
(:mod:`thesislib.qd.studies.chapter4_models`), which ``--run`` runs after the
collections (``--stage`` picks one part); both resume and go on past failures.
``--estimate`` (both) prints what a plan costs on this machine
(:mod:`thesislib.qd.studies.estimate`) instead of running it.

``chapter5`` lists the runs behind chapter 5's notebook
(:func:`thesislib.qd.studies.chapter5.chapter5_jobs`) as ``run`` command lines,
each with its own folder (:func:`thesislib.qd.io.runs.run_name`), ready for a
cluster's job array or GNU parallel; with ``--run`` it runs them one after
another, resuming any that a previous call left unfinished and skipping
finished ones.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
import json
import re
import sys
import typing
from pathlib import Path

from . import dispatch
from . import scale as _scale
from .envs.registry import ENGINES
from .evaluation.executors import open_executor
from .evaluation.pool import WorkerLost
from .interrupts import Interrupted, stop_on_signals
from .manifold import TrainConfig
from .qd.io.checkpoints import CheckpointError, read_state
from .qd.io.precomputed import RESOLUTIONS, write
from .qd.io.precomputed import missing_runs as missing_runs5
from .qd.io.provenance import Call, PrecomputedError
from .qd.io.runs import RunsError, run_name
from .qd.methods.config import RunConfig
from .qd.studies import chapter4_files as ch4_files
from .qd.studies.batch import Batch, start_or_resume
from .qd.studies.chapter4 import chapter4_plan, collection_run, model_jobs, select4, study_folder, study_jobs
from .qd.studies.chapter4_models import run_model_jobs
from .qd.studies.chapter5 import chapter5_jobs, chapter5_plan, planned_jobs, run_config, search_budget, select
from .qd.studies.estimate import estimate_chapter4, estimate_chapter5

_REQUIRED = {"env": "kicker", "method": "poms", "seed": 0}  # RunConfig fields run_config takes positionally
_FROM_BUDGET = {"latent", "n_init", "batch_size", "iterations_per_loop", "train_lr", "train_max_epochs",
                "train_min_epochs", "train_window"}  # what the scale's SearchBudget sets


def _option_fields():
    """``[(option, dest, type, field), ...]``: the ``run`` options, one per RunConfig / TrainConfig field."""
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
    budget = search_budget(_scale.validate(args.scale, "--scale"))
    given = {dest: getattr(args, dest) for _, dest, _, _ in _option_fields() if getattr(args, dest) is not None}
    train = {k[len("train_"):]: given.pop(k) for k in list(given) if k.startswith("train_")}
    required = {k: given.pop(k, default) for k, default in _REQUIRED.items()}
    config = run_config(required["env"], required["method"], required["seed"], budget, **given)
    if train:
        config = dataclasses.replace(config, train=dataclasses.replace(config.train, **train))
    return config, args.loops or budget.loops


def _checkpoint_line(folder: Path) -> str:
    """Which loop the checkpoint in ``folder`` holds, as the user should read it."""
    try:
        state = read_state(folder / "state.json")
        return f"the checkpoint in {folder} holds loop {state['loop']} of {state['target_loops']}"
    except (ValueError, KeyError):  # CheckpointError is a ValueError
        return f"{folder} holds no checkpoint yet"


def _executor(args):
    return open_executor(args.workers, args.scheduler, args.connect_timeout)


def cmd_run(args) -> int:
    if args.loops is not None and args.loops < 1:
        print(f"thesislib: --loops must be a positive integer (the total number of loops); got {args.loops}",
              file=sys.stderr)
        return 2
    out = Path(args.out)
    try:
        with stop_on_signals():
            config, loops = (None, args.loops) if args.resume else _config(args)
            if config is not None and (out / "state.json").exists():  # before any worker starts
                raise CheckpointError(f"{out} already holds a checkpoint; use --resume to continue it")
            with _executor(args) as executor:
                run = start_or_resume(out, config, loops, executor, args.scale, progress=True,
                                      engine=args.engine if args.resume else None)
    except Interrupted as stop:
        print(f"\nthesislib: stopped by {stop}; {_checkpoint_line(out)}. Continue with:\n"
              f"  python -m thesislib run --out {out} --resume", file=sys.stderr)
        return 128 + stop.signum
    except (CheckpointError, ValueError, WorkerLost) as err:
        print(f"thesislib: {err}", file=sys.stderr)
        return 2
    last = run.log[-1]
    print(f"{run.config.method} on {run.config.env}: {last.evaluations} evaluations, {last.size} cells "
          f"({100 * last.coverage:.2f} %), checkpoint in {out}")
    return 0


def _command_line(config, loops: int, scale: str, folder: Path) -> str:
    """The ``run`` command line that makes ``config`` at ``scale``: the options that differ from the defaults."""
    base = run_config(config.env, config.method, config.seed, search_budget(scale))
    parts = ["python -m thesislib run", f"--method {config.method}", f"--env {config.env}", f"--seed {config.seed}",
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
    scale = _scale.validate(args.scale, "--scale")
    if args.seeds is not None and args.seeds < 1:
        print(f"thesislib: --seeds must be a positive integer; got {args.seeds}", file=sys.stderr)
        return 2
    try:
        plan = select(chapter5_plan(scale, seeds=args.seeds), args.study, args.budget_factor)
    except ValueError as err:
        print(f"thesislib: {str(err).replace('budget_factor', '--budget-factor')}", file=sys.stderr)
        return 2
    if args.loops is not None and args.loops < 1:
        print(f"thesislib: --loops must be a positive integer; got {args.loops}", file=sys.stderr)
        return 2
    jobs = chapter5_jobs(plan)
    if args.loops is not None:  # a pilot: the same runs, stopped early (the command without --loops continues them)
        jobs = [(config, min(loops, args.loops)) for config, loops in jobs]
    if args.engine is not None:  # the same runs, stepped by another engine (the same bits: not in their names)
        jobs = [(dataclasses.replace(config, engine=args.engine), loops) for config, loops in jobs]
    root = Path(args.out)
    if args.estimate:
        print(estimate_chapter5(plan, args.workers, dask=bool(args.scheduler), runs_folder=root,
                                loops=args.loops).text())
        return 0
    if not args.run:
        for config, loops in jobs:
            print(_command_line(config, loops, scale, root / run_name(config)))
        return 0
    batch = Batch(jobs, root, scale, report=lambda line, ok: print(line, file=sys.stdout if ok else sys.stderr,
                                                                    flush=True))
    # on record from its start (the code the runs import: a commit made while they run is not theirs)
    try:
        call = Call(root, args.argv, dt.datetime.now(dt.timezone.utc), lambda: (batch.done, len(batch.failed)),
                    _plan_record(plan, args))
    except ValueError as err:  # THESISLIB_HEARTBEAT naming no interval
        print(f"thesislib: {err}", file=sys.stderr)
        return 2
    try:
        with stop_on_signals(), call, _executor(args) as executor:  # the call closes by how the block ends
            batch.run(executor)
    except Interrupted as stop:
        current = batch.current
        print(f"\nthesislib: stopped by {stop} during {current.name if current else 'the start'}; "
              f"{_checkpoint_line(current) if current else 'no run started'}. Continue all runs with the same "
              f"command (finished runs are skipped, unfinished ones resumed).", file=sys.stderr)
        return 128 + stop.signum
    except ValueError as err:  # before any run: an unreachable scheduler, a bad option
        print(f"thesislib: {err}", file=sys.stderr)
        return 2
    if batch.skipped:
        print(f"thesislib: {len(batch.skipped)} runs were being made by another call into {root} and were left "
              f"to it: {', '.join(batch.skipped)}", file=sys.stderr)
    if batch.failed:
        print(f"thesislib: {len(batch.failed)} of {len(jobs)} runs failed (the others are done); run the same "
              f"command again to retry them:\n  " + "\n  ".join(batch.failed), file=sys.stderr)
        return 1
    return 0


def cmd_chapter4(args) -> int:
    scale = _scale.validate(args.scale, "--scale")
    try:
        plan = select4(chapter4_plan(scale), args.study, args.budget_factor)
    except ValueError as err:
        print(f"thesislib: {str(err).replace('budget_factor', '--budget-factor')}", file=sys.stderr)
        return 2
    root = Path(args.out)
    try:
        by_study = _chapter4_jobs(plan, args.collection)
    except ValueError as err:
        print(f"thesislib: {err}", file=sys.stderr)
        return 2
    if args.estimate:
        if args.collection:
            print("thesislib: --estimate prices whole studies; --collection is not used for it", file=sys.stderr)
        print(estimate_chapter4(plan, args.workers, dask=bool(args.scheduler)).text())
        return 0
    folders = {study_folder(st, config) for st, jobs in by_study for config, _ in jobs}
    models = [job for job in model_jobs(plan) if job[0] in folders]
    factor = f" --budget-factor {args.budget_factor}" if args.budget_factor != 1 else ""
    if not args.run:
        for st, jobs in by_study:
            for config, _ in jobs:
                print(f"python -m thesislib chapter4 --scale {scale} --study {st.name}{factor} "
                      f"--collection {config.add_condition}/{config.seed} --out {root} --run --stage collections")
        studies = "".join(f" --study {st.name}" for st in plan.studies)
        only = "".join(f" --collection {c}" for c in args.collection or ())
        print(f"# then, on the finished collections, the autoencoder studies ({len(models)} jobs):\n"
              f"python -m thesislib chapter4 --scale {scale}{studies}{factor} --out {root}{only} --run --stage models")
        return 0
    report = lambda line, ok: print(line, file=sys.stdout if ok else sys.stderr, flush=True)  # noqa: E731
    done, failed, current = 0, [], None

    def progress() -> tuple[int, int]:  # what the heartbeat records: this call's finished jobs so far
        batch = current  # the collections batch under way, whose jobs are not in done yet
        return done + (batch.done if batch else 0), len(failed) + (len(batch.failed) if batch else 0)

    try:
        call = Call(root, args.argv, dt.datetime.now(dt.timezone.utc), progress,
                    {"kind": "chapter4", "scale": plan.scale, "studies": [st.name for st in plan.studies],
                     "budget_factor": args.budget_factor})
    except ValueError as err:  # THESISLIB_HEARTBEAT naming no interval
        print(f"thesislib: {err}", file=sys.stderr)
        return 2
    try:
        with stop_on_signals(), call, _executor(args) as executor:  # the call closes by how the block ends
            if args.stage in ("all", "collections"):
                for st, jobs in by_study:
                    batch = Batch(jobs, root / st.name, scale, report=report, build=collection_run,
                                  stop_size=st.stop_size)
                    current = batch
                    batch.run(executor)
                    current = None
                    done += batch.done
                    failed += [f"{st.name}/{line}" for line in batch.failed]
            if args.stage in ("all", "models"):
                current = None
                d, f = run_model_jobs(models, root, executor, report=report)
                done, failed = done + d, failed + f
    except Interrupted as stop:  # the call's record counted the collections it finished (progress)
        folder = current.current if current is not None else None
        print(f"\nthesislib: stopped by {stop}"
              + (f" during {folder}; {_checkpoint_line(folder)}" if folder else "")
              + ". Continue with the same command (finished collections and model jobs are skipped, unfinished "
              "collections resumed).", file=sys.stderr)
        return 128 + stop.signum
    except ValueError as err:
        print(f"thesislib: {err}", file=sys.stderr)
        return 2
    if failed:
        print(f"thesislib: {len(failed)} jobs failed (the others are done); run the same command again to retry "
              f"them:\n  " + "\n  ".join(failed), file=sys.stderr)
        return 1
    return 0


def _chapter4_jobs(plan, wanted=None) -> list:
    """``[(study, [(RunConfig, loops), ...]), ...]`` of ``plan``; with ``wanted`` (``--collection`` values,
    ``CONDITION/SEED``), only those collections."""
    by_study = [(st, study_jobs(st)) for st in plan.studies]
    if not wanted:
        return by_study
    chosen = set()
    for value in wanted:
        condition, _, seed = value.partition("/")
        seed_ok = re.fullmatch(r"[0-9]+", seed) is not None
        ok = [st for st in plan.studies if condition in st.conditions and seed_ok and int(seed) < st.seeds]
        if not ok:
            known = "; ".join(f"{st.name}: {', '.join(st.conditions)} with seeds 0-{st.seeds - 1}"
                              for st in plan.studies)
            raise ValueError(f"--collection must be CONDITION/SEED of the chosen studies ({known}); got {value!r}")
        chosen.add((condition, int(seed)))
    return [(st, [(c, n) for c, n in jobs if (c.add_condition, c.seed) in chosen]) for st, jobs in by_study]


def _plan_record(plan, args) -> dict:
    """What ``provenance.json`` says about the plan a ``chapter5 --run`` call ran."""
    return {"scale": plan.scale, "studies": [st.name for st in plan.studies], "budget_factor": args.budget_factor,
            "budget_factor_multiplies": "loops", "seeds": plan.studies[0].seeds if plan.studies else 0,
            "engine": args.engine or RunConfig.engine}


def _planned_jobs5(prov_path: Path, studies=None):
    """The jobs the calls recorded in ``prov_path`` planned (:func:`~thesislib.qd.studies.chapter5.planned_jobs`),
    of ``studies`` only if given."""
    return planned_jobs(json.loads(prov_path.read_text(encoding="utf-8")), studies) if prov_path.exists() else None


def cmd_summarise(args) -> int:
    try:
        prov = Path(args.runs) / "provenance.json"
        kind = json.loads(prov.read_text(encoding="utf-8")).get("kind") if prov.exists() else None
        if args.merge and kind not in ("chapter4", None):  # None: no provenance, which write names
            raise PrecomputedError(f"--merge adds the collections or runs of a study made in parts; {args.runs} "
                                   f"is of kind {kind!r}, not a chapter-4 or chapter-5 runs folder")
        chapter4 = kind == "chapter4" or (args.merge and not prov.exists())
        if ((args.study or args.resolution != "iteration" or args.loops is not None)
                and (chapter4 or not prov.exists())):
            raise PrecomputedError(f"--study, --resolution and --loops write the runs of a chapter-5 runs folder; "
                                   f"{args.runs} is not one with a recorded plan")
        if args.loops is not None and args.loops < 1:
            raise PrecomputedError(f"--loops must be a positive integer; got {args.loops}")
        out = (ch4_files.write(args.runs, args.out, merge=args.merge) if chapter4
               else write(args.runs, args.out, jobs=_planned_jobs5(prov),
                          keep=_planned_jobs5(prov, args.study) if args.study else None, studies=args.study,
                          resolution=args.resolution, loops=args.loops, merge=args.merge))
    except (PrecomputedError, RunsError, ValueError) as err:
        print(f"thesislib: {err}", file=sys.stderr)
        return 2
    print(f"summaries of the runs in {args.runs} with their provenance: {out} ({out.stat().st_size / 1e6:.2f} MB)")
    if not chapter4:
        missing = missing_runs5(out)
        print(f"{out} lacks {len(missing)} runs of its plan (unfinished or not started): {', '.join(missing)}"
              if missing else f"{out} holds every run of its plan")
    else:
        held, _, missing = ch4_files.read_partial(out)
        print(f"{out} holds {len(held)} of {len(held) + len(missing)} collections"
              + (f"; still missing: {', '.join(missing)}" if missing else ": the study is complete"))
    return 0


def _positive(kind, what: str):
    """An argparse type: ``kind(text)`` if it is above zero, else an error naming ``what`` is allowed."""
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            value = None
        if value is None or not value > 0:
            raise argparse.ArgumentTypeError(f"must be {what}; got {text!r}")
        return value
    return parse


def _add_executor_args(p) -> None:
    p.add_argument("--workers", type=_positive(int, "a positive integer (1: evaluate in this process)"), default=1,
                   help="process-pool workers for the evaluations (1: in this process)")
    p.add_argument("--scheduler", default=None, help="a Dask scheduler address (instead of --workers)")
    p.add_argument("--connect-timeout", type=_positive(float, "a positive number of seconds"), default=10.0,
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
    p = sub.add_parser("run", aliases=["poms"], help="run (or resume) one chapter-5 run, any method, with "
                       "checkpoints (`poms` is its old name)")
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
    c = sub.add_parser("chapter5", help="list (or run) the runs behind chapter 5's notebook at a scale")
    c.add_argument("--scale", default=None, help="smoke, book or full (default: THESISLIB_SCALE)")
    c.add_argument("--seeds", type=int, default=None, help="seeds of the main comparison (default: the scale's)")
    c.add_argument("--out", required=True, help="runs folder (one sub-folder per run)")
    c.add_argument("--run", action="store_true", help="run them here, one after another, instead of printing "
                   "(each call is recorded in --out/provenance.json: command, commit, dates, machine, wall time)")
    c.add_argument("--study", action="append", default=None,
                   help="only this study of the plan (repeatable; e.g. core-kicker, sweep; run only when named: "
                   "the diagnosis, diagnose-*, and the thesis' budget on the Kicker, thesis-kicker and "
                   "thesis-kicker-book)")
    c.add_argument("--engine", choices=ENGINES, default=None,
                   help="how every run steps its episodes (default: compiled, the fastest; the same evaluations "
                   "on every engine, so a run may resume on another)")
    c.add_argument("--budget-factor", type=int, default=1,
                   help="times as many loops as the scale gives (each loop as long, the model retrained after "
                   "each, the same initial population)")
    c.add_argument("--loops", type=int, default=None,
                   help="a pilot: stop every run after this many loops (the same command without --loops "
                   "continues them; --estimate then reads their epochs and archive sizes from --out)")
    _add_executor_args(c)
    c.add_argument("--estimate", action="store_true", help="print what the plan costs on this machine (evaluations, "
                   "measured throughput, training time, wall time on --workers cores or Dask workers) instead")
    g = sub.add_parser("chapter4",
                       help="list (or run) the collections and autoencoder studies behind chapter 4's notebook")
    g.add_argument("--scale", default=None, help="smoke, book or full (default: THESISLIB_SCALE)")
    g.add_argument("--out", required=True, help="runs folder (one sub-folder per study and collection)")
    g.add_argument("--run", action="store_true", help="run them here instead of printing (each call is recorded in "
                   "--out/provenance.json: command, commit, dates, machine, wall time)")
    g.add_argument("--stage", choices=("all", "collections", "models"), default="all",
                   help="with --run: the collections, the autoencoder studies on finished ones, or both (default)")
    g.add_argument("--study", action="append", default=None,
                   help="only this study of the plan (repeatable; collections, large, thousand)")
    g.add_argument("--budget-factor", type=int, default=1,
                   help="times as many MAP-Elites iterations per collection (the same initial policies)")
    g.add_argument("--collection", action="append", default=None, metavar="CONDITION/SEED",
                   help="only this collection (repeatable; e.g. neighbour-different/2) and its autoencoder studies")
    g.add_argument("--estimate", action="store_true", help="print what the plan costs on this machine instead")
    _add_executor_args(g)
    s = sub.add_parser("summarise", help="write the summaries of a runs folder, with its provenance, to one JSON file")
    s.add_argument("--runs", required=True, help="a folder made by `chapter5 --run` or `chapter4 --run`")
    s.add_argument("--out", required=True, help="the JSON file to write (e.g. book/precomputed/<name>.json)")
    s.add_argument("--merge", action="store_true",
                   help="a study made in parts (on several machines or sessions, or whose runs folder was lost "
                   "after a part was committed): add this folder's finished collections (chapter 4, a study run "
                   "to a stop size) or runs (chapter 5) to those --out holds")
    s.add_argument("--resolution", choices=RESOLUTIONS, default="iteration",
                   help="chapter 5: the logs' rows, one per iteration (default) or one per loop (events summed "
                   "over the loop, the archive at its end: runs of 10^6 evaluations in a file under 5 MB)")
    s.add_argument("--study", action="append", default=None, metavar="NAME",
                   help="chapter 5: only the runs of this study of the folder's plan (repeatable; one folder "
                   "committed as several files, each under the size limit)")
    s.add_argument("--loops", type=int, default=None,
                   help="chapter 5: runs that have reached this many loops count as finished (stopped by `chapter5 "
                   "--run --loops N`: a study at the largest budget that fits, or an interim file); the file "
                   "records it")
    return parser


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    args.argv = argv
    if args.command == "scale":
        return _scale.main()
    if args.command == "dispatch":
        return dispatch.main(["--status"] if args.status else [])
    if args.command == "summarise":
        return cmd_summarise(args)
    try:  # THESISLIB_SCALE or --scale naming no scale: one line naming the allowed ones
        if args.scale is None:
            args.scale = _scale.current()
        if args.command == "chapter4":
            return cmd_chapter4(args)
        return cmd_chapter5(args) if args.command == "chapter5" else cmd_run(args)
    except _scale.ScaleError as err:
        print(f"thesislib: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
