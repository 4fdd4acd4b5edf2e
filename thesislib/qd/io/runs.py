"""Chapter-5 run summaries, in memory or read back from the folders the command line writes.

A *summary* is a plain dict that the chapter's figures and claims are computed from::

    {"method", "env", "seed", "mixing", "variant", "sigma", "scaling", "train", "initial_add", "scale", "log",
     "cells", "values", "fitness", "timing", "n_cells", "loops", "folder", "reconstruction", "matching",
     "matching_first_order", "showcase"}

``log`` is the run's :class:`~thesislib.qd.core.loop.LogEntry` list as dicts (evaluations,
coverage, mixing ratio, what each kind of child did, ...); ``train`` the model's training settings
(:class:`~thesislib.manifold.TrainConfig` as a dict; ``None`` without a model, absent from files
written before issue 39); ``initial_add`` the add condition that kept the initial batch's elites (the
authors' bookkeeping keeps each cell's first policy; absent from files written before issue 41);
``cells`` / ``values`` / ``fitness`` are the final elites, shapes
``(n,)``, ``(n, D)``, ``(n,)``; ``reconstruction`` the model's per-loop relative reconstruction errors
(:attr:`~thesislib.qd.core.retraining.Retraining.history`, empty without a model); ``matching`` the
per-loop matching factors of ``pinv-matched`` (measured on the decoded steps), ``matching_first_order``
the first-order ones beside them; ``showcase`` a few elites spread across the final archive with their
parameters, for pictures of what the run found (:func:`thesislib.qd.core.showcase.showcase`; never written
to a summary file). :func:`summarise` makes one from a finished
:class:`~thesislib.qd.core.loop.MapElites` run; :func:`load_run` reads one from a checkpoint folder
through :func:`thesislib.qd.io.checkpoints.resume` (JSON, ``.npz`` with ``allow_pickle=False``, model
weights with ``weights_only=True``); :func:`load_runs` reads every run under a folder, which is
how chapter 5's notebook plots thesis-scale runs made on a cluster (``THESISLIB_RUNS=path``).

Run folders are named by :func:`run_name`: ``<env>/<method>[-<variant>]/seed-<seed>``, where the
variant (:func:`variant`) lists what differs from the method's defaults (a mixing, a sigma, ...).
"""

from __future__ import annotations

from pathlib import Path

from ..core.showcase import showcase
from ..methods.config import RunConfig
from .checkpoints import resume

__all__ = ["RunsError", "summarise", "run_name", "summary_name", "variant", "load_run", "load_runs", "missing_runs",
           "runs_scale", "load_model"]


class RunsError(ValueError):
    """A runs folder that is empty, incomplete or mixes scales."""


def variant(config) -> str:
    """What sets ``config`` apart from its method's defaults on its environment, as a name part:
    ``""`` for the defaults, else e.g. ``"ucb"`` (a mixing), ``"sigma0.001"``, ``"variance"``,
    ``"authors-bookkeeping"``, a ``label``."""
    base = RunConfig(env=config.env, method=config.method)
    tags = [config.mixing] if config.mixing != base.mixing else []
    if config.scaling != base.scaling:
        tags.append(config.scaling)
    if config.sigma != base.sigma:
        tags.append(f"sigma{config.sigma:g}")
    if config.param_noise != base.param_noise:
        tags.append(config.param_noise)
    if config.ae_init != base.ae_init:
        tags.append(f"init-{config.ae_init}")
    if config.add_condition != base.add_condition:
        tags.append(config.add_condition)
    if config.bookkeeping != base.bookkeeping:
        tags.append(f"{config.bookkeeping}-bookkeeping")
    if config.held_out != base.held_out and config.bookkeeping == base.bookkeeping:
        tags.append(f"held-out-{config.held_out}")
    if config.label:
        tags.append(config.label)
    return "-".join(tags)


def summarise(run, scale: str | None = None) -> dict:
    """The summary of a finished :class:`~thesislib.qd.core.loop.MapElites` run built from a RunConfig
    (see the module docstring)."""
    a, cfg = run.archive, run.config
    return {"method": cfg.method, "env": cfg.env, "seed": cfg.seed, "mixing": cfg.mixing, "variant": variant(cfg),
            "sigma": cfg.sigma, "scaling": cfg.scaling, "train": dict(vars(cfg.train)) if cfg.uses_model else None,
            "initial_add": run.initial_add_condition or cfg.add_condition,
            "scale": scale if scale is not None else run.meta.get("scale"), "log": [e.to_dict() for e in run.log],
            "cells": a.cells.copy(), "values": a.values.copy(), "fitness": a.fitness.copy(),
            "timing": dict(run.timing), "n_cells": a.descriptor.n_cells, "loops": run.loop, "folder": None,
            "reconstruction": [] if run.retraining is None else [dict(r) for r in run.retraining.history],
            "matching": list(getattr(run.emitter, "factors", [])),
            "matching_first_order": list(getattr(run.emitter, "first_order", [])), "showcase": showcase(a)}


def run_name(config) -> str:
    """The folder of ``config``'s run inside a runs folder, e.g. ``kicker/poms/seed-0``, or
    ``striker2d/poms-ucb/seed-0`` for a variant (:func:`variant`)."""
    return _name(config.env, config.method, variant(config), config.seed)


def summary_name(summary: dict) -> str:
    """:func:`run_name` of the run a summary (:func:`summarise`) comes from."""
    return _name(summary["env"], summary["method"], summary["variant"], summary["seed"])


def _name(env: str, method: str, tag: str, seed: int) -> str:
    return f"{env}/{method}{'-' + tag if tag else ''}/seed-{seed}"


def _resume(folder: Path):
    """The run checkpointed in ``folder`` (:func:`thesislib.qd.io.checkpoints.resume` reads it)."""
    if not (folder / "state.json").exists():
        raise RunsError(f"{folder} holds no run (state.json is missing)")
    return resume(folder)


def load_run(folder, params: bool = False) -> dict:
    """The summary of the run checkpointed in ``folder`` (its last completed loop).

    ``params=True`` adds the elites' parameters (``"params"``, shape ``(n, P)``).
    """
    folder = Path(folder)
    run = _resume(folder)
    out = summarise(run)
    out["folder"] = str(folder)
    if params:
        out["params"] = run.archive.params.copy()
    return out


def load_runs(root, params: bool = False) -> list[dict]:
    """Every run under ``root`` (any depth), sorted by folder; :class:`RunsError` if there is none."""
    root = Path(root)
    if not root.is_dir():
        raise RunsError(f"runs folder {root} does not exist")
    folders = sorted(p.parent for p in root.rglob("state.json"))
    if not folders:
        raise RunsError(f"no runs under {root} (no state.json found); make them with "
                        "`python -m thesislib chapter5 --out {root} --run`")
    return [load_run(f, params=params) for f in folders]


def runs_scale(runs: list[dict]) -> str:
    """The one scale the runs were made at; :class:`RunsError` if they mix scales or do not say."""
    scales = sorted({str(r["scale"]) for r in runs})
    if len(scales) != 1 or scales[0] == "None":
        raise RunsError(f"the runs must come from one scale recorded by the command line; found {scales}")
    return scales[0]


def missing_runs(runs: list[dict], jobs) -> list[str]:
    """Names (:func:`run_name`) of the jobs ``[(config, loops), ...]`` with no finished run in ``runs``."""
    done = {(r["env"], r["method"], r["variant"], r["seed"]): r["loops"] for r in runs}
    out = []
    for config, loops in jobs:
        key = (config.env, config.method, variant(config), config.seed)
        if done.get(key, -1) < loops:
            out.append(run_name(config))
    return out


def load_model(folder):
    """The manifold model of the run in ``folder`` at its last loop, with its config: ``(model, config)``."""
    folder = Path(folder)
    run = _resume(folder)
    if run.retraining is None:
        raise RunsError(f"{folder} is a {run.config.method} run, which has no manifold model")
    run.retraining.model.eval()
    return run.retraining.model, run.config
