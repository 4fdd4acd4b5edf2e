"""Manifold models over policy parameters (thesis ch. 4): AE variants, PCA, training, decoder Jacobian.

* :mod:`.models`    AE-FC, AE-CNN, VAE, Lipschitz AE, PCA; :func:`make_model`
* :mod:`.training`  :func:`train` with the thesis' optimiser, split and stopping rule
* :mod:`.fit_checkpoint` :class:`FitCheckpoint`: a fit that outlasts its process resumes where it stopped
* :mod:`.jacobian`  batched decoder Jacobian, the per-output reference, T(z)
"""

from .. import dispatch as _dispatch

_dispatch.pin_torch()  # oneDNN off: the convolutional AE's convolutions through ATen + MKL, pinned

from .fit_checkpoint import FitCheckpoint
from .jacobian import (
                       decoder_jacobian,
                       decoder_jacobian_loop,
                       decoder_jacobian_vmap,
                       latent_grid,
                       transformation,
                       transformation_map,
)
from .models import AECNN, AEFC, MODELS, VAE, LipschitzAE, PCAModel, make_model, xavier_init
from .training import TrainConfig, TrainHistory, train

__all__ = ["AECNN", "AEFC", "MODELS", "VAE", "LipschitzAE", "PCAModel", "make_model", "xavier_init", "TrainConfig",
           "TrainHistory", "train", "FitCheckpoint", "decoder_jacobian", "decoder_jacobian_vmap",
           "decoder_jacobian_loop", "latent_grid", "transformation", "transformation_map"]
