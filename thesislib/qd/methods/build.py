"""Building a run from its configuration: the one place that turns a method name into a loop.

:func:`make_run` reads the method's entry in the registry
(:mod:`thesislib.qd.methods.registry`, Table 5.1), builds its manifold model
when it has one (Algorithm 2's initial model, Xavier-initialised as in the
authors' code unless the configuration says ``torch``), wraps it in the
retraining hook, makes the method's emitter and hands all of it to the core
loop (:class:`~thesislib.qd.core.loop.MapElites`), which knows nothing of
method names. Every generator of the run derives from ``config.seed``.
"""

from __future__ import annotations

from ...envs.registry import env_info
from ...manifold import make_model, xavier_init
from ...seeding import make_rng, torch_generator, torch_scope
from ..core.loop import MapElites
from ..core.retraining import Retraining
from .config import RunConfig
from .registry import get_method

__all__ = ["make_run", "Run"]


class Run(MapElites):
    """A MAP-Elites run built from a :class:`RunConfig`: the core loop, plus the configuration it was
    built from (what a checkpoint stores, resume rebuilds and a summary names). The loop itself holds
    none; ``loop`` are its other keyword arguments (the emitter's model hook, the random streams...)."""

    def __init__(self, config: RunConfig, emitter, **loop):
        if not isinstance(config, RunConfig):
            raise TypeError(f"config must be a RunConfig; got {type(config).__name__}")
        super().__init__(config.env, emitter, config.add_condition, batch_size=config.batch_size,
                         n_init=config.n_init, seed=config.seed, iterations_per_loop=config.iterations_per_loop,
                         torch_threads=config.torch_threads, engine=config.engine, name=config.method, **loop)
        self.config = config


def make_run(config: RunConfig, executor=None) -> Run:
    """The run of ``config``: its method's emitter, model and defaults, evaluated on ``executor``
    (``None``: in process; a ``concurrent.futures.Executor`` or a Dask ``Client``)."""
    if not isinstance(config, RunConfig):
        raise TypeError(f"config must be a RunConfig; got {type(config).__name__}")
    method = get_method(config.method)
    spec = env_info(config.env).policy
    retraining = None
    if method.uses_model:
        with torch_scope(config.seed, "poms-model"):  # nn.Linear's default init draws from torch's generator
            model = make_model(method.model, spec, config.latent, config.hidden)
        if config.ae_init == "xavier":
            xavier_init(model, torch_generator(config.seed, "poms-model", "xavier"))
        retraining = Retraining(model, config.train, config.seed, config.bookkeeping, config.held_out)
    return Run(config, method.emitter(config, spec, retraining), init=method.init, executor=executor,
               retraining=retraining, rng=make_rng(config.seed, "poms", config.env, config.method),
               archive_rng=make_rng(config.seed, "poms-archive", config.env),
               initial_add_condition="timing-first" if config.bookkeeping == "authors" else None)
