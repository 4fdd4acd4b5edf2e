"""The same digests under the code paths another CPU would pick (issue 19).

Each case below is a fresh process whose environment makes the numeric libraries choose what
another CPU would make them choose: torch's kernel level (``ATEN_CPU_CAPABILITY``), MKL's code path
(``MKL_ENABLE_INSTRUCTIONS``), OpenBLAS's core type (``OPENBLAS_CORETYPE``), numpy's SIMD loops
(``NPY_DISABLE_CPU_FEATURES``) and oneDNN's ISA (``ONEDNN_MAX_CPU_ISA``). Every digest of
``tests/qd_digests.py`` must come out as recorded. The pins of :mod:`thesislib.dispatch` either
override the choice at the process' start (torch, OpenBLAS, numpy, oneDNN) or make it irrelevant
(MKL's branch under conditional reproducibility). Two checks show that the cases test something: an
SSE-only CPU's choices with the pins off must fail the recorded digests (on any CPU), and an AVX2 CPU's
choices with the pins off must differ from this CPU's own wherever the two processes run other library
code (read from ``dispatch.settings()``, not from the CPU's name; nothing to compare where they run the same).

Each case covers several libraries at once, as a real CPU would; together they cover every level of
each that this CPU can run (an AVX-512 level is skipped where the CPU lacks it).
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import qd_digests as D

from thesislib import dispatch
from thesislib.paths import REPO_ROOT

pytestmark = pytest.mark.long  # minutes in all: left out of `make test-fast`

HERE = Path(__file__).resolve().parent
FLAGS = set(dispatch.cpu()["flags"].split())
AVX512 = {"avx512f", "avx512bw", "avx512vl", "avx512dq"} <= FLAGS
NO_AVX512 = "X86_V4,AVX512_ICL,AVX512_SPR"

# name: (environment, needs AVX-512). ATEN x MKL x OpenBLAS x numpy x oneDNN, as one CPU would pick them.
CASES = {
    "sse-only": ({"ATEN_CPU_CAPABILITY": "default", "MKL_ENABLE_INSTRUCTIONS": "SSE4_2",
                  "OPENBLAS_CORETYPE": "Prescott", "NPY_DISABLE_CPU_FEATURES": "X86_V3," + NO_AVX512,
                  "ONEDNN_MAX_CPU_ISA": "SSE41"}, False),
    "nehalem": ({"ATEN_CPU_CAPABILITY": "default", "MKL_ENABLE_INSTRUCTIONS": "SSE4_2", "OPENBLAS_CORETYPE": "Nehalem",
                 "NPY_DISABLE_CPU_FEATURES": "X86_V3," + NO_AVX512}, False),
    "sandybridge": ({"ATEN_CPU_CAPABILITY": "default", "MKL_ENABLE_INSTRUCTIONS": "AVX",
                     "OPENBLAS_CORETYPE": "Sandybridge", "NPY_DISABLE_CPU_FEATURES": "X86_V3," + NO_AVX512}, False),
    "haswell": ({"ATEN_CPU_CAPABILITY": "avx2", "MKL_ENABLE_INSTRUCTIONS": "AVX2", "OPENBLAS_CORETYPE": "Haswell",
                 "NPY_DISABLE_CPU_FEATURES": NO_AVX512, "ONEDNN_MAX_CPU_ISA": "AVX2"}, False),
    "zen": ({"ATEN_CPU_CAPABILITY": "avx2", "MKL_ENABLE_INSTRUCTIONS": "AVX2", "OPENBLAS_CORETYPE": "Zen",
             "NPY_DISABLE_CPU_FEATURES": NO_AVX512, "ONEDNN_MAX_CPU_ISA": "AVX2"}, False),
    "skylakex": ({"ATEN_CPU_CAPABILITY": "avx512", "MKL_ENABLE_INSTRUCTIONS": "AVX512",
                  "OPENBLAS_CORETYPE": "SkylakeX", "ONEDNN_MAX_CPU_ISA": "AVX512_CORE"}, True),
    "cooperlake": ({"ATEN_CPU_CAPABILITY": "avx512", "MKL_ENABLE_INSTRUCTIONS": "AVX512_E1",
                    "OPENBLAS_CORETYPE": "Cooperlake", "ONEDNN_MAX_CPU_ISA": "AVX512_CORE_BF16"}, True),
    "this-cpu": ({}, False),  # whatever this CPU picks by itself (here: the highest levels it has)
    # numpy's OpenBLAS threads, as a 1-core machine or a many-core one would run them
    "one-blas-thread": ({"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}, False),
    "eight-blas-threads": ({"OPENBLAS_NUM_THREADS": "8"}, False),
}
#: thread counts the parent may carry (a Dask LocalCluster's nannies set them to 1 in this process)
THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
#: what a host may set for OpenBLAS (some set OPENBLAS_CORETYPE=Haswell): left out of the unpinned cases, which
#: ask for the libraries' own choices on this CPU
HOST_OPENBLAS = ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")
CONTROL = "zen"  # an AVX2 CPU's choices: with the pins off, compared with this CPU's own
UNPINNED = "sse-only"  # a choice no x86-64-v3 CPU makes by itself: with the pins off, the recorded digests must fail
#: what each library runs (dispatch.settings), with the digests that follow it when it changes. OpenBLAS'
#: Zen target runs the Haswell kernels, so the two are one family.
DECIDES = {
    "torch_capability": ("ch5/kicker/poms/seed-0", "ch4/models"),
    "numpy_simd": ("ch2/gp-posterior",),
    "openblas": ("ch5/panda/mape-iso/seed-0",),
}
_OPENBLAS_FAMILY = {"Zen": "Haswell"}


def _digests(env_extra: dict, pins: bool) -> dict:
    """``{"digests", "settings"}`` of tests/qd_digests.py in a fresh process with ``env_extra``."""
    drop = set(dispatch.PINS) | {dispatch.SWITCH} | set(THREADS) | (set() if pins else set(HOST_OPENBLAS))
    env = {k: v for k, v in os.environ.items() if k not in drop}
    env.update(env_extra, THESISLIB_SCALE="smoke", PYTHONPATH=str(REPO_ROOT))
    if not pins:
        env[dispatch.SWITCH] = "native"
    out = subprocess.run([sys.executable, str(HERE / "qd_digests.py"), "--settings"], env=env, capture_output=True,
                         text=True, timeout=1200)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout)


def _cases() -> list[str]:
    return [name for name, (_, needs_avx512) in CASES.items() if AVX512 or not needs_avx512]


@pytest.fixture(scope="module")
def results():
    """Every case's digests and settings, two processes at a time (the machine has two cores)."""
    jobs = [(name, CASES[name][0], True) for name in _cases()]
    jobs += [("control-pinned-off", CASES[CONTROL][0], False), ("this-cpu-pinned-off", {}, False),
             ("unpinned-pinned-off", CASES[UNPINNED][0], False)]
    with cf.ThreadPoolExecutor(2) as pool:
        futures = {name: pool.submit(_digests, env, pins) for name, env, pins in jobs}
        return {name: f.result() for name, f in futures.items()}


def _expected() -> dict:
    return {**D.expected(), **{k: D.expected_eval(k) for k in D.EVAL}}


@pytest.mark.skipif(dispatch.level_holds() is False, reason=f"this CPU is below {dispatch.LEVEL}: the pins cannot hold")
@pytest.mark.parametrize("case", _cases())
def test_digests_are_the_recorded_ones_whatever_the_cpu_would_pick(case, results):
    expected, got = _expected(), results[case]["digests"]
    differing = sorted(k for k in expected if got.get(k) != expected[k])
    assert not differing, f"{case}: {len(differing)} digests differ: {differing[:6]}"


def runs_differently(a: dict, b: dict) -> dict:
    """``{library: (a's, b's)}`` for each library of :data:`DECIDES` whose code differs between the settings
    ``a`` and ``b`` (``dispatch.settings()`` of two processes)."""
    def family(lib, value):
        return _OPENBLAS_FAMILY.get(value, value) if lib == "openblas" else value

    return {lib: (a.get(lib), b.get(lib)) for lib in DECIDES if family(lib, a.get(lib)) != family(lib, b.get(lib))}


def test_the_cases_can_tell_cpus_apart(results):
    """With the pins off, the control (an AVX2 CPU's choices) and this CPU's own choices give other digests
    wherever a library runs other code in the two (read from what each process ran, not from the CPU's
    name): the cases above test something on this machine. Where this CPU's own choices are the control's,
    there is nothing to tell apart here."""
    a, b = results["control-pinned-off"], results["this-cpu-pinned-off"]
    libs = runs_differently(a["settings"], b["settings"])
    if not libs:
        pytest.skip(f"this CPU runs the control's code with the pins off "
                    f"({ {k: a['settings'].get(k) for k in DECIDES} })")
    differing = {k for k in a["digests"] if a["digests"][k] != b["digests"][k]}
    for lib, (ours, theirs) in libs.items():
        assert differing & set(DECIDES[lib]), (
            f"{lib} runs {ours} in the control and {theirs} here, yet {DECIDES[lib]} agree"
        )
    assert "ch4/kicker/fitness" not in differing  # model-free Box2D: float32 actions hide OpenBLAS' roundings


def test_the_pinned_cases_would_fail_without_the_pins(results):
    """The check behind every pinned case: an SSE-only CPU's choices with the pins off (torch's DEFAULT
    kernels, OpenBLAS' Prescott kernels, numpy without AVX2, MKL's SSE4.2 path) run other code than the pins
    on any CPU, and give other autoencoder, PCA, Panda and GP digests than the recorded ones."""
    got, expected = results["unpinned-pinned-off"], _expected()
    assert runs_differently(got["settings"], results["haswell"]["settings"]).keys() == set(DECIDES)
    differing = {k for k in expected if got["digests"].get(k) != expected[k]}
    assert {"ch5/kicker/poms/seed-0", "ch4/models", "ch5/striker2d/poms-pca/seed-0", "ch5/panda/mape-iso/seed-0",
            "ch2/gp-posterior"} <= differing, sorted(differing)


@pytest.mark.skipif(dispatch.level_holds() is False, reason=f"this CPU is below {dispatch.LEVEL}: the pins cannot hold")
def test_workers_inherit_the_pins(tmp_path):
    """A spawned pool worker runs the pinned code even when the parent's environment asked for other
    code before thesislib was imported (the pins override it)."""
    code = ("import thesislib, json; from thesislib.evaluation.pool import process_pool; "
            "from thesislib import dispatch\n"
            "def probe():\n"
            "    import numpy, torch; import thesislib.manifold; from thesislib import dispatch\n"
            "    return dispatch.problems()\n"
            "if __name__ == '__main__':\n"
            "    with process_pool(1) as pool:\n"
            "        print(json.dumps(pool.submit(probe).result()))\n")
    env = {k: v for k, v in os.environ.items() if k != dispatch.SWITCH}
    env.update(CASES["skylakex"][0], PYTHONPATH=str(REPO_ROOT))
    script = tmp_path / "dispatch_probe.py"
    script.write_text(code)
    out = subprocess.run([sys.executable, str(script)], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []


def test_numpy_loaded_first_is_reported_in_one_line():
    env = {k: v for k, v in os.environ.items() if k not in dispatch.PINS and k != dispatch.SWITCH}
    env.update(OPENBLAS_CORETYPE="Zen", PYTHONPATH=str(REPO_ROOT))
    out = subprocess.run([sys.executable, "-c", "import numpy, thesislib"], env=env, capture_output=True, text=True,
                         timeout=120)
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 0 and len(lines) == 1
    assert "numpy was imported before thesislib" in lines[0] and "tests/qd/test_regression.py" in lines[0]
    quiet = subprocess.run([sys.executable, "-c", "import thesislib, numpy"], env=env, capture_output=True, text=True,
                           timeout=120)
    assert quiet.returncode == 0 and quiet.stderr.strip() == ""


def test_dask_workers_without_the_pins_are_named_in_one_line(capsys):
    """Workers of a LocalCluster inherit the pins; a worker started without them is reported once."""
    import numpy as np
    from distributed import Client, LocalCluster

    from thesislib.envs.registry import env_info
    from thesislib.evaluation import evaluate
    from thesislib.policies import init_uniform

    P = init_uniform(env_info("striker2d").policy, 2, np.random.default_rng(0))
    for worker_env, expect in (({}, False), ({dispatch.SWITCH: "native"}, True)):
        with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                          env=worker_env) as cluster, Client(cluster) as client:
            evaluate("striker2d", P, executor=client)
            evaluate("striker2d", P, executor=client)
        err = capsys.readouterr().err
        lines = [line for line in err.splitlines() if "Dask worker" in line]
        assert len(lines) == (1 if expect else 0), err[-1500:]
        if expect:
            assert "THESISLIB_DISPATCH=native" in lines[0] and "env $(python -m thesislib dispatch)" in lines[0]


def test_claims_files_record_what_decided_their_numbers():
    from thesislib.claims import ClaimsTable

    m = ClaimsTable("ch0_example", "smoke").to_dict()["machine"]
    assert m["dispatch"]["pins"] == dispatch.PINS and m["cpu"]["arch"] and m["versions"]["numpy"]
    assert m["fingerprint"] == dispatch.fingerprint() and m["problems"] == dispatch.problems()


def test_the_pins_can_be_printed_for_a_shell_and_turned_off():
    words = subprocess.run([sys.executable, "-m", "thesislib", "dispatch"], capture_output=True, text=True,
                           env=dict(os.environ, PYTHONPATH=str(REPO_ROOT)), check=True).stdout.split()
    assert dict(w.split("=", 1) for w in words) == dispatch.PINS
    off = subprocess.run([sys.executable, "-c",
                          "import thesislib, os, json; print(json.dumps(thesislib.dispatch.problems()))"],
                         capture_output=True, text=True, check=True,
                         env=dict(os.environ, PYTHONPATH=str(REPO_ROOT), THESISLIB_DISPATCH="native"))
    assert json.loads(off.stdout) == ["THESISLIB_DISPATCH=native: the pins are off"]
