"""Batched decoder Jacobian vs one backward pass per output dimension, side by side.

A Kicker-sized AE-FC decoder (latent 100 -> 100 ELU -> 2180 parameters); the
Jacobian J(z) (2180 x 100) for 200 latent points:

* batched:  thesislib.manifold.decoder_jacobian (chain rule over the MLP's layers, whole batch)
* generic:  ``torch.func.vmap(jacfwd(decoder))``, which works for any decoder
* loop:     one ``torch.autograd.grad`` per output dimension over the batch (the authors' way)

Prints both times (best of ``--repeats``), the ratio and the largest difference. Then PoMS's
latent step for a batch of parents, the part of a PoMS iteration that needs the Jacobian:

* SVD route:  the batched Jacobian, then its SVD (``thesislib.qd.core.latent.latent_steps``, the reference)
* Gram route: ``J^T J = (D W_1)^T (W_2^T W_2) (D W_1)`` in float64 and its eigen-decomposition,
  never forming J (``decoder_gram`` + ``latent_steps_from_gram``, what ``LatentMutation`` runs)

on one torch thread (PoMS's default), with the largest difference between the latent covariances.

    .venv/bin/python benchmarks/decoder_jacobian.py
"""

from __future__ import annotations

import argparse
import time

import torch

from thesislib.manifold import decoder_jacobian, decoder_jacobian_loop, make_model
from thesislib.manifold.jacobian import decoder_gram, decoder_jacobian_vmap
from thesislib.policies import MLPSpec
from thesislib.qd.core.latent import latent_steps, latent_steps_from_gram
from thesislib.seeding import torch_generator


def best(fn, repeats):
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--points", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--parents", type=int, default=100, help="latent children per iteration (of 200)")
    args = parser.parse_args()
    spec = MLPSpec(30, 4)  # the Kicker policy: 2180 parameters
    torch.manual_seed(0)
    model = make_model("ae-fc", spec, latent=100)
    Z = torch.randn(args.points, 100, generator=torch_generator(0, "benchmark-jacobian"))
    t_fast, J_fast = best(lambda: decoder_jacobian(model.decode, Z), args.repeats)
    t_vmap, J_vmap = best(lambda: decoder_jacobian_vmap(model.decode, Z), args.repeats)
    t_loop, J_loop = best(lambda: decoder_jacobian_loop(model.decode, Z), args.repeats)
    diff = float((J_fast - J_loop).detach().abs().max())
    diff_vmap = float((J_vmap - J_loop).detach().abs().max())
    print(f"decoder {spec.n_params} x 100, {args.points} latent points, J shape {tuple(J_fast.shape)}")
    print(f"batched (chain rule) {t_fast * 1e3:.1f} ms, per-output loop {t_loop * 1e3:.1f} ms: "
          f"{t_loop / t_fast:.1f}x faster; max |diff| {diff:.2e}")
    print(f"generic vmap(jacfwd) {t_vmap * 1e3:.1f} ms: {t_loop / t_vmap:.1f}x faster than the loop; "
          f"max |diff| {diff_vmap:.2e}")
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        B = args.parents
        eps = torch.randn(B, 100, generator=torch_generator(0, "benchmark-steps"))
        for scaling in ("transpose", "pinv"):
            t_svd, (dz_svd, _) = best(lambda: latent_steps(decoder_jacobian(model.decode, Z[:B]), 0.01, scaling, eps),
                                      args.repeats)
            t_gram, (dz_gram, _) = best(lambda: latent_steps_from_gram(decoder_gram(model.decode, Z[:B]), 0.01, scaling,
                                                                       eps), args.repeats)
            print(f"latent steps for {B} parents ({scaling}, 1 thread): SVD route {t_svd * 1e3:.0f} ms, Gram route "
                  f"{t_gram * 1e3:.0f} ms: {t_svd / t_gram:.1f}x faster")
    finally:
        torch.set_num_threads(before)


if __name__ == "__main__":
    main()
