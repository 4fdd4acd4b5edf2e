"""Digests of the single numeric operations an autoencoder run is made of, on small fixed inputs (issue 38).

The regression digests (``tests/qd_digests.py``) say *that* a run gives other bits on a machine; these
say *which operation* does. Each entry below is one operation as ``thesislib`` calls it -- a Linear
layer forward and backward (MKL's sgemm), ELU, the loss and its reduction, one fused Adam step, a few
training steps, the decoder Jacobian and Gram matrix, PoMS's latent steps, the SVD, ``eigh``, a
convolution -- on inputs drawn from numpy's integer-exact generator, with one torch thread and the pins
of :mod:`thesislib.dispatch`. ``tests/data/op_digests.json`` records them; ``tests/test_op_digests.py``
requires them on every machine.

``REFERENCE`` holds operations ``thesislib`` avoids because they follow the CPU's vendor: torch's float
``sqrt`` (and so the unfused Adam, whose step takes it) goes through MKL's vector maths (VML), whose
square root refines the CPU's ``rsqrtps`` estimate, and Intel and AMD processors give different
estimates. They are printed and recorded for the machine that recorded the fixture, not required.

    python tests/op_digests.py             # every operation's digest (JSON)
    python tests/op_digests.py --compare   # which operations differ from tests/data/op_digests.json
"""

from __future__ import annotations

import thesislib  # noqa: F401  (first: the numeric pins, before numpy and torch load)

# isort: split
import hashlib
import json
from pathlib import Path

import numpy as np

FIXTURE = Path(__file__).parent / "data" / "op_digests.json"


def _digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = a.detach().numpy() if hasattr(a, "detach") else np.asarray(a)
        h.update(str(a.dtype).encode())
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _inputs(seed: int, *shape, scale: float = 1.0, dtype=np.float32):
    """A fixed tensor: numpy's PCG64 uniform doubles (integer arithmetic, the same on every CPU), cast."""
    import torch

    return torch.from_numpy((np.random.default_rng(seed).uniform(-1, 1, size=shape) * scale).astype(dtype))


def _ae(P: int = 217, M: int = 4, H: int = 100):
    """An AE-FC with fixed weights (uniform, Glorot's range), its parameters float32."""
    import torch

    from thesislib.manifold.models import AEFC

    model = AEFC(P, M, H)
    with torch.no_grad():
        for i, p in enumerate(model.parameters()):
            fan = sum(p.shape) if p.dim() == 2 else 100
            p.copy_(_inputs(100 + i, *p.shape, scale=float(np.sqrt(6.0 / fan))))
    return model


def _ops() -> dict:
    import torch
    import torch.nn.functional as F

    from thesislib.manifold import TrainConfig, train
    from thesislib.manifold.jacobian import decoder_gram, decoder_jacobian
    from thesislib.qd.core.latent import latent_steps, latent_steps_from_gram

    out = {}
    x, W, b = _inputs(1, 64, 217), _inputs(2, 100, 217, scale=0.1), _inputs(3, 100, scale=0.1)
    out["linear/forward"] = lambda: _digest(F.linear(x, W, b))  # sgemm (T, N)

    def linear_backward():
        xr, Wr, br = (t.clone().requires_grad_(True) for t in (x, W, b))
        F.linear(xr, Wr, br).backward(_inputs(4, 64, 100))  # sgemm (N, N) and (N, T), a column sum
        return _digest(xr.grad, Wr.grad, br.grad)

    out["linear/backward"] = linear_backward
    h = _inputs(5, 64, 100, scale=3.0)
    out["elu/forward"] = lambda: _digest(F.elu(h))  # Sleef's expm1

    def elu_backward():
        hr = h.clone().requires_grad_(True)
        F.elu(hr).backward(_inputs(6, 64, 100))
        return _digest(hr.grad)

    out["elu/backward"] = elu_backward

    def sse():
        xh = (x + 0.01 * _inputs(7, 64, 217)).requires_grad_(True)
        loss = ((xh - x) ** 2).sum(dim=1).mean()  # the AE loss (thesislib.manifold.models._sse)
        loss.backward()
        return _digest(loss, xh.grad)

    out["loss/sse"] = sse
    out["exp/float32"] = lambda: _digest(torch.exp(torch.clamp(h, max=0.0)))  # VML's exp (no estimate instructions)

    out["adam/fused-3-steps"] = lambda: _adam_steps(fused=True)

    def training():
        torch.set_num_threads(1)
        model = _ae()
        hist = train(model, _inputs(20, 150, 217, scale=0.5).numpy(),
                     TrainConfig(lr=1e-3, max_epochs=4, min_epochs=2, window=2, seed=3))
        return _digest(np.array(hist.train), np.array(hist.test), *model.state_dict().values())

    out["train/ae-fc-4-epochs"] = training
    Z = _inputs(21, 32, 4)
    out["jacobian/chain"] = lambda: _digest(decoder_jacobian(_ae().decode, Z))
    out["jacobian/gram"] = lambda: _digest(decoder_gram(_ae().decode, Z))

    def steps():
        model = _ae()
        eps = _inputs(22, 32, 4)
        dz_g, _ = latent_steps_from_gram(decoder_gram(model.decode, Z), 0.1, "transpose", eps)
        dz_p, clipped = latent_steps_from_gram(decoder_gram(model.decode, Z), 0.1, "pinv", eps)
        dz_j, _ = latent_steps(decoder_jacobian(model.decode, Z), 0.1, "transpose", eps)
        return _digest(dz_g, dz_p, dz_j, np.array(clipped))

    out["latent/steps"] = steps
    J = _inputs(23, 16, 217, 4)
    out["svd/matrix-norm-2"] = lambda: _digest(torch.linalg.matrix_norm(J, ord=2))  # LAPACK sgesdd

    def eigh():
        A = _inputs(24, 16, 6, 6, dtype=np.float64)
        w, V = torch.linalg.eigh(A @ A.transpose(1, 2))  # LAPACK dsyevd on dgemm's products
        return _digest(w, V.abs())

    out["eigh/float64"] = eigh
    out["cdist"] = lambda: _digest(torch.cdist(x[:32], x[32:]))  # the Lipschitz AE's distances

    def conv():
        img = _inputs(25, 8, 1, 9, 13).requires_grad_(True)
        k = _inputs(26, 4, 1, 3, 3).requires_grad_(True)
        y = F.conv2d(img, k, padding=1)  # im2col + sgemm (oneDNN off)
        y.backward(_inputs(27, *y.shape))
        return _digest(y, img.grad, k.grad)

    out["conv2d/forward-backward"] = conv
    return out


def _reference() -> dict:
    """Operations thesislib does not use, because they follow the CPU vendor (see the module docstring)."""
    import torch

    g = _inputs(30, 100, 217, scale=10.0).abs()
    return {"vml/sqrt-float32": lambda: _digest(torch.sqrt(g)),
            "vml/sqrt-float64": lambda: _digest(torch.sqrt(g.double())),
            "adam/unfused-3-steps": lambda: _adam_steps(fused=False)}


def _adam_steps(fused: bool, steps: int = 3) -> str:
    """``steps`` Adam steps on a (100, 217) parameter from fixed gradients: the fused CPU kernel
    (thesislib's), or the unfused per-tensor step that takes ``torch.sqrt``."""
    import torch

    p = torch.nn.Parameter(_inputs(8, 100, 217, scale=0.1).clone())
    opt = torch.optim.Adam([p], lr=1e-3, betas=(0.9, 0.999), eps=1e-8,
                           **({"fused": True} if fused else {"foreach": False}))
    for k in range(steps):
        p.grad = _inputs(9 + k, 100, 217, scale=10.0 ** -k)
        opt.step()
    return _digest(p, opt.state[p]["exp_avg"], opt.state[p]["exp_avg_sq"])


def compute(reference: bool = False) -> dict[str, str]:
    """``{operation: sha256}`` with one torch thread (the reference operations instead if ``reference``)."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return {name: fn() for name, fn in (_reference() if reference else _ops()).items()}
    finally:
        torch.set_num_threads(before)


def expected() -> dict[str, str]:
    return {k: v["digest"] for k, v in json.loads(FIXTURE.read_text())["ops"].items()}


if __name__ == "__main__":
    import sys

    if "--compare" in sys.argv:
        data = json.loads(FIXTURE.read_text())
        got, ref = compute(), compute(reference=True)
        for name, entry in data["ops"].items():
            print(f"{'same' if got.get(name) == entry['digest'] else 'DIFFERS':8s} {name}  ({entry['what']})")
        for name, entry in data["reference"]["ops"].items():
            print(f"{'same' if ref.get(name) == entry['digest'] else 'differs':8s} {name}  (reference: "
                  f"recorded on {data['reference']['cpu']}; not required)")
    else:
        print(json.dumps({"ops": compute(), "reference": compute(reference=True)}, indent=1, sort_keys=True))
