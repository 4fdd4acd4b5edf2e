"""What the numeric pins cost (thesislib.dispatch): pinned against the libraries' own choices, side by side.

Each workload runs in a fresh process (the pins are read when numpy and torch load), with the pins
on and with ``THESISLIB_DISPATCH=native``, alternating, best of ``--rounds``; it prints each
workload's seconds per side and the ratio pinned / native (above 1: the pins cost that factor).

* ``train``:   one loop's autoencoder training at book scale (AE-FC, a Kicker-sized collection of
  1,000 policies, 300 epochs at most, batch 64, one torch thread, as a chapter-5 run trains), with Adam's
  fused kernel as ``thesislib.manifold.train`` runs it;
* ``train-unfused``: the same with the unfused Adam that ran before issue 38 (its ``torch.sqrt`` goes
  through MKL's vector maths, whose bits follow the CPU vendor), for the before/after ratio;
* ``cnn``:     the convolutional AE of chapter 4, 20 epochs (oneDNN off when pinned);
* ``latent``:  PoMS's latent steps (Gram matrix and ``eigh``) for 200 parents;
* ``rollout``: 40 lean Kicker episodes (the policy's ``obs @ W`` on OpenBLAS' Haswell kernels when pinned);
* ``gp``:      chapter 3's GP posterior over a 150 x 150 grid after 150 trials (numpy / OpenBLAS).

    .venv/bin/python benchmarks/dispatch_cost.py [--rounds 3] [--only train,rollout]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

_TRAIN = """
import torch
from thesislib.envs.registry import env_info
from thesislib.manifold import TrainConfig, make_model, train
torch.set_num_threads(1)
spec = env_info("kicker").policy
X = np.random.default_rng(0).uniform(-1, 1, size=({n}, spec.n_params)) * 0.3
torch.manual_seed(0)
model = make_model("{model}", spec, latent=10)
t = time.perf_counter()
train(model, X, TrainConfig(lr=1e-3, max_epochs={epochs}, min_epochs={min_epochs}, window={min_epochs}))
"""

_UNFUSED = """
_adam = torch.optim.Adam
torch.optim.Adam = lambda params, fused=None, **kw: _adam(params, foreach=False, **kw)
"""

WORKLOADS = {
    "train": _TRAIN.format(n=1000, model="ae-fc", epochs=300, min_epochs=100),
    "train-unfused": _TRAIN.format(n=1000, model="ae-fc", epochs=300, min_epochs=100).replace(
        "torch.set_num_threads(1)\n", "torch.set_num_threads(1)\n" + _UNFUSED),
    "cnn": _TRAIN.format(n=300, model="ae-cnn", epochs=20, min_epochs=20),
    "latent": """
import torch
from thesislib.envs.registry import env_info
from thesislib.manifold import make_model
from thesislib.manifold.jacobian import decoder_gram
from thesislib.qd.core.latent import latent_steps_from_gram
torch.set_num_threads(1)
spec = env_info("kicker").policy
torch.manual_seed(0)
model = make_model("ae-fc", spec, latent=10).eval()
Z = torch.randn(200, 10)
g = torch.Generator().manual_seed(0)
t = time.perf_counter()
for _ in range(5):
    latent_steps_from_gram(decoder_gram(model.decode, Z), 0.1, "transpose", torch.randn(200, 10, generator=g))
""",
    "rollout": """
from thesislib.evaluation import evaluate
from thesislib.envs.registry import env_info
from thesislib.policies import init_uniform
P = init_uniform(env_info("kicker").policy, 40, np.random.default_rng(0))
evaluate("kicker", P[:2])
t = time.perf_counter()
evaluate("kicker", P)
""",
    "gp": """
from thesislib.gp import ExactGP, make_kernel
rng = np.random.default_rng(0)
u = np.linspace(-1, 1, 150)
grid = np.stack(np.meshgrid(u, u), -1).reshape(-1, 2)
X = grid[rng.choice(len(grid), 150, replace=False)]
y = np.sin(3 * X[:, 0]) * np.cos(2 * X[:, 1])
t = time.perf_counter()
for _ in range(3):
    ExactGP(make_kernel("rq", sigma_l=0.1, alpha=1.0), noise=1e-6).fit(X, y).predict(grid)
""",
}


def run(name: str, pinned: bool) -> float:
    code = "import time\nimport thesislib\nimport numpy as np\n" + WORKLOADS[name] + \
        "\nprint(time.perf_counter() - t)\n"
    env = dict(os.environ, PYTHONPATH=str(ROOT), THESISLIB_SCALE="book")
    for key in ("ATEN_CPU_CAPABILITY", "MKL_CBWR", "OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES"):
        env.pop(key, None)
    env["THESISLIB_DISPATCH"] = "pinned" if pinned else "native"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--only", default=",".join(WORKLOADS))
    args = parser.parse_args()
    rows = {}
    for name in args.only.split(","):
        best = {True: float("inf"), False: float("inf")}
        for _ in range(args.rounds):
            for pinned in (False, True):  # alternating, so drift on a shared machine hits both sides
                best[pinned] = min(best[pinned], run(name, pinned))
        rows[name] = {"pinned_s": round(best[True], 3), "native_s": round(best[False], 3),
                      "ratio": round(best[True] / best[False], 3)}
        print(f"{name:8s} pinned {best[True]:8.3f} s   native {best[False]:8.3f} s   "
              f"pinned/native {best[True] / best[False]:.2f}x", flush=True)
    if {"train", "train-unfused"} <= rows.keys():
        before, after = rows["train-unfused"]["pinned_s"], rows["train"]["pinned_s"]
        print(f"train pinned, fused Adam / unfused Adam (after / before issue 38): {after / before:.2f}x", flush=True)
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
