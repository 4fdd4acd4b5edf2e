"""The operations of an autoencoder run give the recorded bits, and none of them follows the CPU vendor (issue 38).

``tests/op_digests.py`` digests each operation on fixed inputs; ``tests/data/op_digests.json`` holds the
digests every CPU at the pinned level must give. What made the AMD EPYC differ from the Intel Xeon was
torch's float ``sqrt``: MKL's vector maths (VML) refines the CPU's ``rsqrtps`` estimate, and the two
vendors estimate differently. The last test counts, with a preloaded library (``tests/native/vml_count.c``),
every VML call that chapter 4's model study and chapter 5's autoencoder runs make, and allows only the
functions whose reproducible (COMPATIBLE) kernels use no estimate instruction.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import op_digests as O
import pytest

from thesislib import dispatch
from thesislib.paths import REPO_ROOT

HERE = Path(__file__).resolve().parent

#: VML functions whose COMPATIBLE kernels (``mkl_vml_kernel_*_EXHAynn`` in libtorch_cpu.so) contain no
#: rcpps / rsqrtps: exp, sin, cos, tanh, erf, erfc, erfinv, trunc, and float ln. The others -- sqrt, the
#: float64 ln, log2, log10, tan, atan, asin, acos -- start from an estimate whose bits follow the vendor
#: (``objdump -d libtorch_cpu.so`` lists the instructions per kernel).
VML_ALLOWED = {f"vm{t}{f}" for t in "sd" for f in ("Exp", "Sin", "Cos", "Tanh", "Erf", "Erfc", "ErfInv", "Trunc")}
VML_ALLOWED |= {"vmsLn", "vsLn"}


@pytest.mark.skipif(dispatch.level_holds() is False, reason=f"this CPU is below {dispatch.LEVEL}: the pins cannot hold")
def test_every_operation_gives_the_recorded_bits():
    got, want = O.compute(), O.expected()
    assert set(got) == set(want)
    differing = sorted(k for k in want if got[k] != want[k])
    assert not differing, f"operations that differ from tests/data/op_digests.json: {differing}"


@pytest.mark.slow
@pytest.mark.skipif(dispatch.level_holds() is False, reason=f"this CPU is below {dispatch.LEVEL}: the pins cannot hold")
def test_every_operation_gives_the_recorded_bits_under_another_cpus_choices():
    """What an SSE-only CPU's libraries would pick (torch's DEFAULT kernels, MKL's SSE4.2 path, OpenBLAS'
    Prescott kernels, numpy without AVX2): the pins override or neutralise it."""
    env = {k: v for k, v in os.environ.items() if k not in dispatch.PINS and k != dispatch.SWITCH}
    env.update(ATEN_CPU_CAPABILITY="default", MKL_ENABLE_INSTRUCTIONS="SSE4_2", OPENBLAS_CORETYPE="Prescott",
               NPY_DISABLE_CPU_FEATURES="X86_V3,X86_V4,AVX512_ICL,AVX512_SPR", PYTHONPATH=str(REPO_ROOT))
    out = subprocess.run([sys.executable, str(HERE / "op_digests.py")], env=env, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    got = json.loads(out.stdout)["ops"]
    assert {k: got[k] for k in O.expected()} == O.expected()


def test_the_fixture_says_what_each_operation_is():
    data = json.loads(O.FIXTURE.read_text())
    assert data["recorded"] and data["why"] and data["reference"]["why"]
    assert all(entry["what"] for entry in data["ops"].values())
    assert {"linear/forward", "linear/backward", "adam/fused-3-steps", "elu/forward", "loss/sse",
            "jacobian/chain", "train/ae-fc-4-epochs"} <= set(data["ops"])


_AUDIT = """
import thesislib, json, sys
sys.path.insert(0, {tests!r})
import qd_digests as D
import torch
D.ch4_models_digest()  # every model kind trained, T(z) maps
for key, config, loops in D.ch5_jobs():
    if key in ("ch5/kicker/poms/seed-0", "ch5/kicker/poms/seed-0-transpose", "ch5/striker2d/dde/seed-0",
               "ch5/kicker/poms-no-jacobian/seed-0", "ch5/striker2d/poms-ucb/seed-0"):
        D.ch5_digest(config, loops)
print("RUNS-DONE", flush=True)
torch.sqrt(torch.rand(1000))  # the control: this one must be counted
"""


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler for the counting library")
def test_autoencoder_runs_call_no_vml_function_whose_bits_follow_the_vendor(tmp_path):
    import torch

    lib = tmp_path / "vml_count.so"
    subprocess.run(["cc", "-shared", "-fPIC", "-O1", "-o", str(lib), str(HERE / "native" / "vml_count.c"), "-ldl"],
                   check=True, capture_output=True)
    torch_cpu = Path(torch.__file__).parent / "lib" / "libtorch_cpu.so"
    env = dict(os.environ, LD_PRELOAD=str(lib), TORCH_CPU_SO=str(torch_cpu), THESISLIB_SCALE="smoke",
               PYTHONPATH=str(REPO_ROOT))
    out = subprocess.run([sys.executable, "-c", _AUDIT.format(tests=str(HERE))], env=env, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0 and "RUNS-DONE" in out.stdout, out.stderr[-3000:]
    counts = {}
    for line in out.stderr.splitlines():
        if line.startswith("VMLCOUNT "):
            _, name, n = line.split()
            counts[name] = counts.get(name, 0) + int(n)
    assert counts.get("vmsSqrt", 0) >= 1, f"the control call was not counted: the audit sees nothing ({counts})"
    counts["vmsSqrt"] -= 1
    called = {name for name, n in counts.items() if n}
    assert called <= VML_ALLOWED, f"VML functions whose bits follow the CPU vendor: {sorted(called - VML_ALLOWED)}"
