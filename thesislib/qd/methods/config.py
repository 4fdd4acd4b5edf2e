"""The configuration of one chapter-5 run, every field documented where it is declared.

The command line builds its ``poms`` options from these fields
(:func:`thesislib.cli.build_parser`): each field's ``metadata["help"]`` is its
help text, ``metadata["choices"]`` its allowed values. A field left ``None``
takes the method's default (:mod:`thesislib.qd.methods.registry`, Table 5.1), so a
stored configuration is always complete.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields

from ...envs.registry import ENGINES, env_info
from ...manifold import TrainConfig
from ..core.archive import ADD_CONDITIONS
from ..core.latent import SCALINGS
from ..core.mixing import MIXINGS
from ..core.retraining import BOOKKEEPINGS, HELD_OUT
from .registry import METHOD_NAMES, get_method, table_latent

__all__ = ["RunConfig"]


def _doc(help: str, choices=None) -> dict:
    return {"help": help, "choices": tuple(choices) if choices is not None else None}


@dataclass(frozen=True)
class RunConfig:
    """Hyper-parameters of one run of a chapter-5 method (thesis Table 5.1 and §5.4)."""

    env: str = field(default="kicker", metadata=_doc("environment name (thesislib.envs.registry, or registered "
                                                     "with register_env)"))
    method: str = field(default="poms", metadata=_doc("the method (thesislib.qd.methods.registry)", METHOD_NAMES))
    seed: int = field(default=0, metadata=_doc("run seed; every generator of the run derives from it"))
    latent: int | None = field(default=None, metadata=_doc("latent size of the manifold model (default: Table "
                                                           "5.1's for the environment)"))
    hidden: int = field(default=100, metadata=_doc("hidden units of the autoencoder's two hidden layers"))
    sigma: float | None = field(default=None, metadata=_doc(
        "mutation size: PoMS's Sigma_theta = sigma I (a variance for latent children, the standard deviation of "
        "parameter-space children), MAPE-Iso's standard deviation (0.1), Iso+LineDD's and DDE's sigma_iso "
        "(default: the method's)"))
    scaling: str | None = field(default=None, metadata=_doc(
        "latent covariance of PoMS: transpose (eq. 5.7) or pinv (default: the method's)", SCALINGS))
    mixing: str | None = field(default=None, metadata=_doc(
        "how PoMS chooses latent or parameter-space children (default: the method's, region)", MIXINGS))
    param_noise: str | None = field(default=None, metadata=_doc(
        "what sigma is for PoMS's parameter-space children: std (theta + sigma N(0, I), the authors' code) or "
        "variance (theta + N(0, sigma I), Sigma_theta as the thesis writes it) (default: std)", ("std", "variance")))
    ae_init: str | None = field(default=None, metadata=_doc(
        "the autoencoder's initial weights: xavier (Algorithm 2; Keras' default, which the authors' code used) or "
        "torch (PyTorch's default) (default: xavier)", ("xavier", "torch")))
    bookkeeping: str | None = field(default=None, metadata=_doc(
        "how a method with a manifold model keeps its training set and errors: book (train on the archive's "
        "elites, every elite's error recomputed at each retraining, region mixing compares squared errors, as "
        "the algorithms are written) or authors (the authors' code, which the thesis' figures were made with: "
        "the initial archive keeps each cell's first policy, the model trains on a dataset that gains each new "
        "cell's elite at the retraining after it was found, an elite's error is computed when it enters, 0 for "
        "a latent child, and never refreshed, unsquared errors against their mean) (default: book)",
        BOOKKEEPINGS))
    held_out: str | None = field(default=None, metadata=_doc(
        "which elites a retraining holds out: replaced (the oldest by id; a replacement takes a new id, so "
        "those replaced least recently) or found (those of the cells found first); the authors' bookkeeping "
        "holds out its dataset's oldest, the cells found first (default: replaced; found with bookkeeping "
        "authors)", HELD_OUT))
    label: str = field(default="", metadata=_doc(
        "a name part for the run's folder and summary, for a variant whose difference lies in fields that "
        "its scale sets (the loop shape, the training): e.g. thesis-shape"))
    add_condition: str = field(default="random", metadata=_doc(
        "the archive's add condition (thesis §4.3.2; PoMS's runs keep a random elite). Chapter 4's collections "
        "are made by `python -m thesislib chapter4 --collection CONDITION/SEED`, whose random streams are named "
        "by the add condition; a run made here names them by the method, so it is another collection",
        ADD_CONDITIONS))
    n_init: int = field(default=2000, metadata=_doc("initial random policies"))
    batch_size: int = field(default=200, metadata=_doc("offspring per iteration"))
    iterations_per_loop: int = field(default=100, metadata=_doc("iterations between two retrainings of the model"))
    train: TrainConfig = field(default_factory=TrainConfig, metadata=_doc("the model's training (thesislib.manifold)"))
    torch_threads: int = field(default=1, metadata=_doc(
        "torch threads while the run trains and mutates: float reductions depend on it, so it is part of the "
        "run's identity (1: the same archive on any machine)"))
    engine: str = field(default="compiled", metadata=_doc(
        "how episodes are stepped (thesislib.envs.registry): compiled (the fastest; the lean engine where it is "
        "not built), lean, or gymnasium (step by step, with rendering, for debugging a task). All three give "
        "bit-identical evaluations, so the engine is not part of the run's identity: a run may resume on "
        "another", ENGINES))

    def __post_init__(self):
        env_info(self.env)
        m = get_method(self.method)
        fill = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731 (frozen dataclass)
        for name in ("seed", "hidden", "n_init", "batch_size", "iterations_per_loop", "torch_threads"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < (0 if name == "seed" else 1):
                raise ValueError(f"{name} must be a {'non-negative' if name == 'seed' else 'positive'} integer; "
                                 f"got {v!r}")
        if self.engine not in ENGINES:
            raise ValueError(f"engine must be one of {', '.join(ENGINES)}; got {self.engine!r}")
        if self.add_condition not in ADD_CONDITIONS:
            raise ValueError(f"add_condition must be one of {', '.join(ADD_CONDITIONS)}; got {self.add_condition!r}")
        if m.uses_model:
            fill("latent", table_latent(self.env) if self.latent is None else self.latent)
            if isinstance(self.latent, bool) or not isinstance(self.latent, int) or self.latent < 1:
                raise ValueError(f"latent must be a positive integer; got {self.latent!r}")
        elif self.latent is not None:
            raise ValueError(f"method {self.method} has no manifold model, so latent must be left unset; "
                             f"got {self.latent!r}")
        if m.sigma is not None:
            fill("sigma", m.sigma(self.env) if self.sigma is None else float(self.sigma))
            if not self.sigma > 0:
                raise ValueError(f"sigma must be positive; got {self.sigma!r}")
        elif self.sigma is not None:
            raise ValueError(f"method {self.method} has no mutation size, so sigma must be left unset; "
                             f"got {self.sigma!r}")
        if m.latent:
            fill("scaling", m.scalings[0] if self.scaling is None else self.scaling)
            if self.scaling not in m.scalings:
                raise ValueError(f"scaling of {self.method} must be one of {', '.join(m.scalings)}; "
                                 f"got {self.scaling!r}")
            fill("mixing", m.mixings[0] if self.mixing is None else self.mixing)
            if self.mixing not in m.mixings:
                raise ValueError(f"mixing of {self.method} must be one of {', '.join(m.mixings)}; got {self.mixing!r}")
            fill("param_noise", "std" if self.param_noise is None else self.param_noise)
            if self.param_noise not in ("std", "variance"):
                raise ValueError(f"param_noise must be 'std' or 'variance'; got {self.param_noise!r}")
        else:
            for name in ("scaling", "mixing", "param_noise"):
                if getattr(self, name) is not None:
                    raise ValueError(f"method {self.method} does not mutate in a latent space, so {name} must be "
                                     f"left unset; got {getattr(self, name)!r}")
        if m.model is not None and m.model != "pca":
            fill("ae_init", "xavier" if self.ae_init is None else self.ae_init)
            if self.ae_init not in ("xavier", "torch"):
                raise ValueError(f"ae_init must be 'xavier' or 'torch'; got {self.ae_init!r}")
        elif self.ae_init is not None:
            raise ValueError(f"method {self.method} has no autoencoder, so ae_init must be left unset; "
                             f"got {self.ae_init!r}")
        if m.uses_model:
            fill("bookkeeping", "book" if self.bookkeeping is None else self.bookkeeping)
            if self.bookkeeping not in BOOKKEEPINGS:
                raise ValueError(f"bookkeeping must be one of {', '.join(BOOKKEEPINGS)}; got {self.bookkeeping!r}")
            default = "found" if self.bookkeeping == "authors" else "replaced"
            fill("held_out", default if self.held_out is None else self.held_out)
            if self.held_out not in HELD_OUT:
                raise ValueError(f"held_out must be one of {', '.join(HELD_OUT)}; got {self.held_out!r}")
            if self.bookkeeping == "authors" and self.held_out != "found":
                raise ValueError("bookkeeping authors holds out its dataset's oldest entries, the cells found first, "
                                 f"so held_out must be found (or unset); got {self.held_out!r}")
        else:
            for name in ("bookkeeping", "held_out"):
                if getattr(self, name) is not None:
                    raise ValueError(f"method {self.method} has no manifold model, so {name} must be left unset; "
                                     f"got {getattr(self, name)!r}")
        if not isinstance(self.label, str) or not all(c.isalnum() or c in "-." for c in self.label):
            raise ValueError(f"label must be a string of letters, digits, '-' and '.' (a folder name part); "
                             f"got {self.label!r}")
        if not isinstance(self.train, TrainConfig):
            raise ValueError(f"train must be a TrainConfig; got {type(self.train).__name__}")
        if not m.uses_model:  # nothing is trained: one canonical value, so equal runs have equal configurations
            fill("train", TrainConfig())

    @property
    def uses_model(self) -> bool:
        return get_method(self.method).uses_model

    @property
    def manifold(self) -> str | None:
        """The manifold model's name, or ``None``."""
        return get_method(self.method).model

    def to_dict(self) -> dict:
        return asdict(self)  # the TrainConfig becomes a nested dict

    @classmethod
    def from_dict(cls, d: dict) -> "RunConfig":
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ValueError(f"unknown configuration fields {', '.join(unknown)}; allowed: {', '.join(sorted(names))}")
        d = dict(d)
        if "train" in d:
            d["train"] = TrainConfig(**d["train"])
        return cls(**d)
