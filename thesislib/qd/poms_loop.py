"""Policy Manifold Search, the loop of thesis Algorithm 2, with checkpoints that resume exactly.

1. Evaluate ``n_init`` random policies into an archive (random add condition) and train the
   manifold model (an autoencoder, or PCA) on the collection.
2. Repeat ``loops`` times: run ``iterations_per_loop`` MAP-Elites iterations whose children come
   from the latent space (:class:`~thesislib.qd.poms.LatentMutation`) or from parameter space
   (``theta + N(0, sigma^2 I)``), as the mixing strategy decides per parent; then retrain the model
   from its previous weights with a fresh optimiser and refresh every elite's reconstruction error
   (the authors' code never refreshed them, and stored 0 for latent children).

After each loop a checkpoint is written: the archive (``.npz``), the model weights
(``torch.save`` of the state dict, loaded with ``weights_only=True``) and a JSON state (generator
states, mixing state, reconstruction errors, the log), the JSON last and atomically, so a killed
run loses at most the current loop. :meth:`PoMS.resume` continues it; the result equals an
uninterrupted run with the same seed.
"""

from __future__ import annotations

import contextlib
import json
import os
import time
import tempfile
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import torch

from ..envs.registry import env_class, env_info
from ..evaluate import evaluate
from ..manifold import TrainConfig, make_model, train
from ..policies import init_glorot, init_uniform
from ..seeding import make_rng, seed_sequence
from .archive import ArchiveError, GridArchive
from .checkpoints import (CheckpointError, atomic_write_text, damaged, deferred_interrupts, fsync_file, fsync_folder,
                          one_line, read_state)
from .emitters import iso_line, select_parents
from .mixing import MIXINGS, Mixing
from .poms import SCALINGS, LatentMutation

__all__ = ["PomsConfig", "PoMS", "CheckpointError", "CHECKPOINT_VERSION", "OPERATORS", "DDE_ARMS"]

CHECKPOINT_VERSION = 1

#: ``operator`` values: PoMS (latent + parameter mutations, mixed) and the baselines of §5.4.3
OPERATORS = ("poms", "mape-iso", "mape-isolinedd", "dde", "ps-uniform", "ps-glorot")
#: DDE's arms: fractions of (reconstructive crossover, iso+line, iso) children (Gaier et al. 2020)
DDE_ARMS = np.array([(0, 0, 1), (.25, 0, .75), (.5, 0, .5), (.75, 0, .25), (1, 0, 0), (0, .25, .75), (0, .5, .5),
                     (0, .75, .25), (0, 1, 0)])


@dataclass(frozen=True)
class PomsConfig:
    """Hyper-parameters of one run (thesis Table 5.1 and §5.4; defaults: PoMS on the Walker).

    ``operator`` picks PoMS or a baseline (:data:`OPERATORS`): ``mape-iso`` (theta + N(0, sigma^2 I)),
    ``mape-isolinedd`` (Iso+LineDD, sigma_iso 0.01, sigma_line 0.2), ``dde`` (DDE: reconstructive
    crossover, iso+line (0.003, 0.1) and iso (0.003) through the same AE, mixed by a 9-arm UCB),
    ``ps-uniform`` / ``ps-glorot`` (fresh random policies only). For PoMS, ``sigma`` is
    Sigma_theta = sigma I for latent children (a variance, as in the authors' code) and the standard
    deviation of parameter-space children; ``manifold="pca"`` gives PoMS-PCA and ``scaling="none"``
    PoMS-no-jacobian. ``torch_threads`` is the torch thread count while the run trains and mutates:
    float reductions depend on it, so it is part of the configuration (1 by default, so that a run
    gives the same archive on any machine, in a notebook, a pool worker or the command line).
    """

    env: str = "walker"
    latent: int = 50
    hidden: int = 100
    sigma: float = 0.1
    scaling: str = "pinv"
    mixing: str = "region"
    manifold: str = "ae-fc"
    n_init: int = 2000
    batch_size: int = 200
    iterations_per_loop: int = 100
    train: TrainConfig = field(default_factory=TrainConfig)
    seed: int = 0
    operator: str = "poms"
    torch_threads: int = 1

    def __post_init__(self):
        env_info(self.env)
        if self.operator not in OPERATORS:
            raise ValueError(f"operator must be one of {', '.join(OPERATORS)}; got {self.operator!r}")
        if self.scaling not in SCALINGS:
            raise ValueError(f"scaling must be one of {', '.join(SCALINGS)}; got {self.scaling!r}")
        if self.mixing not in MIXINGS:
            raise ValueError(f"mixing must be one of {', '.join(MIXINGS)}; got {self.mixing!r}")
        if self.manifold not in ("ae-fc", "pca"):
            raise ValueError(f"manifold must be 'ae-fc' or 'pca'; got {self.manifold!r}")
        if not (isinstance(self.torch_threads, int) and self.torch_threads >= 1):
            raise ValueError(f"torch_threads must be a positive integer; got {self.torch_threads!r}")

    @property
    def uses_model(self) -> bool:
        return self.operator in ("poms", "dde")

    @property
    def method(self) -> str:
        if self.operator != "poms":
            return self.operator
        base = "poms-pca" if self.manifold == "pca" else "poms"
        return base if self.scaling != "none" else f"{base}-no-jacobian"

    def to_dict(self) -> dict:
        d = asdict(self)
        d["train"] = asdict(self.train)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "PomsConfig":
        d = dict(d)
        d["train"] = TrainConfig(**d["train"])
        return cls(**d)


def _rng_state(rng: np.random.Generator) -> dict:
    return rng.bit_generator.state


def _set_rng_state(rng: np.random.Generator, state: dict) -> None:
    rng.bit_generator.state = state


class PoMS:
    """One PoMS run (see the module docstring)."""

    def __init__(self, config: PomsConfig, executor=None):
        self.config = config
        self.executor = executor
        info = env_info(config.env)
        self.spec = info.policy
        self.rng = make_rng(config.seed, "poms", config.env, config.method)
        self.archive = GridArchive(env_class(config.env).descriptor, self.spec.n_params, "random",
                                   rng=make_rng(config.seed, "poms-archive", config.env), env=info.name)
        torch.manual_seed(int(seed_sequence(config.seed, "poms-model").generate_state(1)[0]))
        self.model = make_model(config.manifold, self.spec, config.latent, config.hidden)
        self.mixing = Mixing(config.mixing)
        self.dde_counts = np.ones(len(DDE_ARMS))
        self.dde_values = np.zeros(len(DDE_ARMS))
        self.loop_iteration = 0
        self.timing = {"rollouts": 0.0, "other": 0.0}  # seconds in evaluations vs everything else
        self.errors = np.zeros(0)
        self.loop = 0
        self.target_loops = 0
        self.iteration = 0
        self.evaluations = 0
        self.log: list[dict] = []
        self.meta: dict = {}  # free-form labels saved with the checkpoint (the CLI stores the scale)

    # -- the model -----------------------------------------------------------
    def _fit(self) -> None:
        if not self.config.uses_model:
            return
        X = self.archive.params[: self.archive.size]
        if self.config.manifold == "pca":
            self.model.fit(X, allow_fewer=True)  # early collections may hold fewer policies than M
        else:
            cfg = replace(self.config.train, seed=int(seed_sequence(self.config.seed, "train", str(self.loop))
                                                     .generate_state(1)[0]))
            train(self.model, X, cfg, order=self.archive.ids[: self.archive.size])
        self.errors = self._reconstruction_errors(X)

    def _reconstruction_errors(self, X: np.ndarray) -> np.ndarray:
        if self.config.manifold == "pca":
            return np.linalg.norm(self.model.decode(self.model.encode(X)) - X, axis=1)
        with torch.no_grad():
            x = torch.as_tensor(X, dtype=torch.float32)
            return torch.linalg.norm(self.model(x) - x, dim=1).double().numpy()

    def _latent_std(self) -> np.ndarray:
        X = self.archive.params[: self.archive.size]
        if self.config.manifold == "pca":
            return self.model.encode(X).std(axis=0)
        with torch.no_grad():
            return self.model.encode(torch.as_tensor(X, dtype=torch.float32)).std(dim=0).numpy()

    def _mutator(self) -> LatentMutation:
        model = self.model
        if self.config.manifold == "pca":
            model = _TorchPCA(self.model)
        std = self._latent_std() if self.config.scaling == "none" else None
        return LatentMutation(model, self.config.sigma, self.config.scaling, latent_std=std)

    # -- the loop ------------------------------------------------------------
    def initialise(self) -> None:
        t0 = time.perf_counter()
        init = init_glorot if self.config.operator == "ps-glorot" else init_uniform
        params = init(self.spec, self.config.n_init, self.rng)
        t1 = time.perf_counter()
        batch = evaluate(self.config.env, params, self.executor, trace=False)
        t2 = time.perf_counter()
        self.archive.add(params, batch.cells, batch.descriptors, batch.fitness, 0)
        self.evaluations += len(batch)
        self._fit()
        self.timing["rollouts"] += t2 - t1
        self.timing["other"] += (t1 - t0) + (time.perf_counter() - t2)
        self.log.append(self._log_entry(float("nan"), batch.n_failed))

    def _log_entry(self, mixing_ratio: float, failed: int) -> dict:
        """One log row: counters, coverage, the mixing ratio and the elites' fitness (sum, mean, min)."""
        fit = self.archive.fitness[: self.archive.size]
        empty = fit.size == 0  # every initial policy failed
        return {"loop": self.loop, "iteration": self.iteration, "evaluations": self.evaluations,
                "size": self.archive.size, "coverage": self.archive.coverage, "mixing_ratio": mixing_ratio,
                "failed": failed, "fitness_sum": float(fit.sum()),
                "fitness_mean": float("nan") if empty else float(fit.mean()),
                "fitness_min": float("nan") if empty else float(fit.min())}

    def _children(self, rows: np.ndarray, mutator) -> tuple[np.ndarray, np.ndarray]:
        """Children of the parents in ``rows`` and a mask of those made in the latent space."""
        cfg, rng = self.config, self.rng
        parents = self.archive.params[rows]
        n = parents.shape[0]
        op = cfg.operator
        if op in ("ps-uniform", "ps-glorot"):
            init = init_glorot if op == "ps-glorot" else init_uniform
            return init(self.spec, n, rng), np.zeros(n, dtype=bool)
        if op == "mape-iso":
            return parents + cfg.sigma * rng.standard_normal(parents.shape), np.zeros(n, dtype=bool)
        if op == "mape-isolinedd":
            return iso_line(parents, 0.01, 0.2, rng), np.zeros(n, dtype=bool)
        if op == "dde":
            return self._dde_children(parents), np.zeros(n, dtype=bool)
        threshold = float(self.errors[: self.archive.size].mean())
        latent = self.mixing.decide(self.errors[rows], threshold, rng)
        children = parents + cfg.sigma * rng.standard_normal(parents.shape)
        if latent.any():
            children[latent] = mutator(parents[latent], rng)
        return children, latent

    def _dde_children(self, parents: np.ndarray) -> np.ndarray:
        rng, n = self.rng, parents.shape[0]
        if self.loop_iteration == 0:
            self._dde_arm = int(rng.integers(len(DDE_ARMS)))
        else:
            bonus = np.sqrt(2 * np.log(self.dde_counts.sum()) / self.dde_counts)
            self._dde_arm = int(np.argmax(self.dde_values + bonus))
        fractions = DDE_ARMS[self._dde_arm]
        kinds = rng.choice(3, size=n, p=fractions / fractions.sum())
        children = parents + 0.003 * rng.standard_normal(parents.shape)  # iso
        line = kinds == 1
        if line.any():
            children[line] = iso_line(parents[line], 0.003, 0.1, rng)
        xover = kinds == 0
        if xover.any():
            with torch.no_grad():
                x = torch.as_tensor(parents[xover], dtype=torch.float32)
                children[xover] = 0.5 * (parents[xover] + self.model(x).double().numpy())
        return children

    def step(self, mutator) -> dict:
        cfg = self.config
        t0 = time.perf_counter()
        self.iteration += 1
        rows = select_parents(self.archive, cfg.batch_size, self.rng)
        children, latent = self._children(rows, mutator)
        t1 = time.perf_counter()
        batch = evaluate(cfg.env, children, self.executor, trace=False)
        t2 = time.perf_counter()
        before = self.archive.size
        parent_ids = self.archive.ids[rows] if not cfg.operator.startswith("ps-") else None
        status = self.archive.add(children, batch.cells, batch.descriptors, batch.fitness, self.iteration,
                                  parent_ids)
        self.evaluations += len(batch)
        if cfg.operator == "poms":
            self.mixing.update(latent, status)
        if cfg.operator == "dde":  # only the chosen arm learns (the original decayed every arm)
            reward = float((status > 0).mean())
            self.dde_counts[self._dde_arm] += 1
            self.dde_values[self._dde_arm] += (reward - self.dde_values[self._dde_arm]) / self.dde_counts[self._dde_arm]
        self.loop_iteration += 1
        # reconstruction errors of the new and replacing elites (rows are stable per cell)
        if cfg.uses_model and np.any(status > 0):
            self.errors = np.resize(self.errors, self.archive.size) if self.archive.size > before else self.errors
            changed = np.flatnonzero(status > 0)
            target_rows = np.array([self.archive.elite_at(int(batch.cells[i])) for i in changed])
            self.errors[target_rows] = self._reconstruction_errors(children[changed])
        entry = self._log_entry(float((~latent).mean()) if cfg.operator == "poms" else float("nan"), batch.n_failed)
        self.log.append(entry)
        self.timing["rollouts"] += t2 - t1
        self.timing["other"] += (t1 - t0) + (time.perf_counter() - t2)
        return entry

    def run_loop(self) -> None:
        """One loop: ``iterations_per_loop`` iterations, then retrain and refresh the errors."""
        if self.archive.size == 0:
            self.initialise()
        t = time.perf_counter()
        mutator = self._mutator() if self.config.operator == "poms" else None
        self.timing["other"] += time.perf_counter() - t
        self.loop_iteration = 0
        for _ in range(self.config.iterations_per_loop):
            self.step(mutator)
        self.loop += 1
        t = time.perf_counter()
        self._fit()
        self.timing["other"] += time.perf_counter() - t

    def run(self, loops: int, checkpoint_dir=None, progress: bool = False) -> "PoMS":
        """Run until ``loops`` loops are done (counting loops already done), checkpointing after each."""
        before = torch.get_num_threads()
        torch.set_num_threads(self.config.torch_threads)
        try:
            return self._run(loops, checkpoint_dir, progress)
        finally:
            torch.set_num_threads(before)

    def _run(self, loops: int, checkpoint_dir, progress: bool) -> "PoMS":
        self.target_loops = int(loops)
        if self.archive.size == 0:
            self.initialise()
            if checkpoint_dir is not None:
                self.save_checkpoint(checkpoint_dir)
        bar = None
        if progress:
            from tqdm.auto import tqdm

            bar = tqdm(total=int(loops), initial=self.loop, desc=f"{self.config.method} on {self.config.env}",
                       unit="loop")
        while self.loop < int(loops):
            self.run_loop()
            if checkpoint_dir is not None:
                self.save_checkpoint(checkpoint_dir)
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.close()
        return self

    # -- checkpoints ---------------------------------------------------------
    def save_checkpoint(self, folder) -> Path:
        """Write this loop's checkpoint into ``folder`` (see :mod:`thesislib.qd.checkpoints`).

        New files first, ``state.json`` last and atomically, the previous loop's files deleted after:
        if anything fails, the previous checkpoint stays whole, and a :class:`CheckpointError` names
        the folder. SIGINT / SIGTERM wait until the checkpoint is complete.
        """
        folder = Path(folder)
        tag = f"loop-{self.loop:04d}"
        written: list[Path] = []
        with deferred_interrupts():
            try:
                folder.mkdir(parents=True, exist_ok=True)
                written.append(folder / f"{tag}.npz")
                self.archive.save(written[-1])
                if self.config.uses_model and self.config.manifold != "pca":
                    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".pt")
                    os.close(fd)
                    try:
                        torch.save(self.model.state_dict(), tmp)
                        fsync_file(tmp)
                        written.append(folder / f"{tag}.pt")
                        os.replace(tmp, written[-1])
                    finally:
                        if os.path.exists(tmp):
                            os.unlink(tmp)
                atomic_write_text(folder / "state.json", json.dumps(self._state(tag)))
            except (OSError, RuntimeError) as err:  # torch.save reports a full disk as a RuntimeError
                previous = self._previous_tag(folder)
                for path in written:  # files of the checkpoint that could not be completed
                    if path.name.split(".")[0] != previous:
                        with contextlib.suppress(OSError):
                            path.unlink()
                kept = (f"the checkpoint of loop {int(previous.split('-')[-1])} there is intact" if previous
                        else "there is no earlier checkpoint there")
                reason = getattr(err, "strerror", None) or one_line(err)
                raise CheckpointError(f"could not write the checkpoint of loop {self.loop} into {folder}: "
                                      f"{reason}; {kept}") from None
            fsync_folder(folder)  # the new files are on the disk before the old ones go
            for old in folder.glob("loop-*"):
                if not old.name.startswith(tag):
                    with contextlib.suppress(OSError):
                        old.unlink()
        return folder

    @staticmethod
    def _previous_tag(folder: Path) -> str | None:
        try:
            return read_state(folder / "state.json").get("tag")
        except CheckpointError:
            return None

    def _state(self, tag: str) -> dict:
        return {
            "version": CHECKPOINT_VERSION, "method": self.config.method, "env": self.config.env,
            "config": self.config.to_dict(), "tag": tag, "loop": self.loop, "target_loops": self.target_loops, "iteration": self.iteration,
            "evaluations": self.evaluations, "rng": _rng_state(self.rng), "archive_rng": _rng_state(self.archive.rng),
            "mixing": self.mixing.state(), "errors": self.errors.tolist(), "log": self.log,
            "timing": self.timing, "meta": self.meta,
            "dde": {"counts": self.dde_counts.tolist(), "values": self.dde_values.tolist()},
            "pca": None if not (self.config.uses_model and self.config.manifold == "pca") else {
                "mean": self.model.mean.tolist(), "components": self.model.components.tolist()},
        }

    @classmethod
    def resume(cls, folder, executor=None, expect: PomsConfig | None = None) -> "PoMS":
        """Continue the run checkpointed in ``folder``; ``expect`` must match its method and environment."""
        folder = Path(folder)
        path = folder / "state.json"
        state = read_state(path)
        try:
            return cls._restore(folder, path, state, executor, expect)
        except (CheckpointError, ArchiveError):
            raise
        except (KeyError, TypeError, ValueError, IndexError) as err:  # a field missing or of the wrong kind
            raise damaged(path, err) from None

    @classmethod
    def _restore(cls, folder: Path, path: Path, state: dict, executor, expect) -> "PoMS":
        if state.get("version") != CHECKPOINT_VERSION:
            raise CheckpointError(f"{path}: checkpoint version {state.get('version')!r}, this thesislib "
                                  f"reads version {CHECKPOINT_VERSION}")
        config = PomsConfig.from_dict(state["config"])
        if expect is not None and (expect.method != state["method"] or expect.env != state["env"]):
            raise CheckpointError(f"{path} is a {state['method']} run on {state['env']}, not "
                                  f"{expect.method} on {expect.env}")
        run = cls(config, executor)
        npz = folder / f"{state['tag']}.npz"
        try:
            run.archive = GridArchive.load(npz, env=config.env, rng=run.archive.rng)
        except FileNotFoundError:
            raise CheckpointError(f"{npz} is missing: {path} names it as the archive of loop {state['loop']}") from None
        except ArchiveError:
            raise
        except Exception as err:  # a truncated zip, a missing array, bad JSON in its header...
            raise damaged(npz, err) from None
        if state["pca"] is not None:
            run.model.mean = np.array(state["pca"]["mean"])
            run.model.components = np.array(state["pca"]["components"])
        elif config.uses_model:
            pt = folder / f"{state['tag']}.pt"
            try:
                weights = torch.load(pt, weights_only=True)
            except FileNotFoundError:
                raise CheckpointError(f"{pt} is missing: {path} names it as the model of loop {state['loop']}") from None
            except Exception as err:  # a truncated zip archive, a foreign pickle...
                raise damaged(pt, err) from None
            try:
                run.model.load_state_dict(weights)
            except (RuntimeError, KeyError, TypeError) as err:
                raise damaged(pt, err) from None
        run.dde_counts, run.dde_values = np.array(state["dde"]["counts"]), np.array(state["dde"]["values"])
        _set_rng_state(run.rng, state["rng"])
        _set_rng_state(run.archive.rng, state["archive_rng"])
        run.mixing.load_state(state["mixing"])
        run.errors = np.array(state["errors"])
        run.loop, run.iteration, run.evaluations = state["loop"], state["iteration"], state["evaluations"]
        run.target_loops = state["target_loops"]
        run.log = state["log"]
        run.timing = dict(state.get("timing", run.timing))
        run.meta = dict(state.get("meta", {}))
        return run


class _TorchPCA:
    """PCA behind the torch ``encode``/``decode`` interface (J is the component matrix everywhere)."""

    def __init__(self, pca):
        self.V = torch.as_tensor(pca.components, dtype=torch.float32)
        self.mean = torch.as_tensor(pca.mean, dtype=torch.float32)

    def encode(self, x):
        return (x - self.mean) @ self.V

    def decode(self, z):
        return z @ self.V.T + self.mean
