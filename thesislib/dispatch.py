"""The same numbers on every machine: the numeric libraries' CPU dispatch, pinned.

torch, MKL, oneDNN, OpenBLAS and numpy each pick their machine code by the
CPU they find. Two CPUs then round differently, and a search that branches on
those roundings (which policy enters the archive, which epoch stops training)
ends with other archives. Running the regression digests under the choices
another CPU would make (``tests/test_dispatch.py``) found these sources:

=============================  ==========================================  ==================================
what follows the CPU           what it changed                             pin (``PINS``)
=============================  ==========================================  ==================================
torch's ATen kernels           every autoencoder run: vectorised           ``ATEN_CPU_CAPABILITY=avx2``
(DEFAULT / AVX2 / AVX512)      reductions, tanh, Adam's updates
MKL, torch's BLAS and LAPACK   every autoencoder and PCA run, ``eigh``     ``MKL_CBWR=COMPATIBLE`` (MKL's
                                                                           conditional reproducibility)
MKL's vector maths (VML),      every autoencoder run (Adam's sqrt) and     not called: Adam's fused kernel,
by CPU *vendor*: its sqrt      PoMS's latent scale, Intel against AMD      numpy's sqrt
refines the rsqrtps estimate
oneDNN, torch's convolutions   the convolutional AE (chapter 4)            off: convolutions run as ATen's
(JIT per ISA, cache sizes)                                                 im2col + MKL's gemm
OpenBLAS, numpy's BLAS and     Panda episodes (the policy's ``obs @ W``    ``OPENBLAS_CORETYPE=Haswell``
LAPACK (kernels per core)      goes to PyBullet in float64), PCA's SVD,
                               the GP posterior
numpy's own SIMD loops         the GP posterior (``exp`` differs between   ``NPY_DISABLE_CPU_FEATURES``:
(AVX2 vs AVX-512)              its AVX2 and AVX-512 loops)                 the AVX-512 targets
glibc's libm (FMA variants)    MuJoCo and PyBullet episodes, on CPUs       none needed: the same on every
                               without FMA only                            CPU with FMA
=============================  ==========================================  ==================================

Together the pins fix the level **x86-64-v3** (AVX2 + FMA): every 64-bit x86
CPU since about 2015 (Intel Haswell, AMD Zen) runs the same code, with or
without AVX-512. Pins cannot reach one source, the estimate instructions
(``rcpps``, ``rsqrtps``), whose bits differ between Intel and AMD silicon: MKL's
vector maths uses them for sqrt, float64 log, log2, log10, tan, atan, asin and
acos, so ``thesislib`` does not call those torch functions on its numeric paths
(``tests/test_op_digests.py`` counts the calls). On a CPU below that level, or
another architecture, the pins cannot hold; :func:`report` says so in one line,
naming the tests that will then differ.

The environment variables are read when each library loads (numpy's at
``import numpy``; torch's and MKL's at their first operation), so
:func:`apply` runs when :mod:`thesislib` is imported, before any of them, and
child processes inherit what it set (pool and Dask workers). A program that
imports numpy before thesislib keeps the CPU's own choice for numpy: import
thesislib first, or start Python with the pins in its environment::

    env $(python -m thesislib dispatch) python my_script.py     # or: dask worker ...

``THESISLIB_DISPATCH=native`` turns the pins off (the libraries' own choices,
fastest; results then follow the CPU). Results also depend on torch's thread
count (its parallel reductions split by it): runs fix it themselves
(``RunConfig.torch_threads``), the chapters set it to 2.

Only the standard library is imported here at module level: the pins must be set
before numpy or torch load.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import platform
import sys

__all__ = ["LEVEL", "PINS", "SWITCH", "apply", "pin_torch", "settings", "problems", "report", "provenance",
           "fingerprint", "cpu"]

LEVEL = "x86-64-v3"
#: The environment each process needs, before numpy and torch load (see the module docstring).
PINS = {
    "ATEN_CPU_CAPABILITY": "avx2",
    "MKL_CBWR": "COMPATIBLE",
    "OPENBLAS_CORETYPE": "Haswell",
    "NPY_DISABLE_CPU_FEATURES": "X86_V4,AVX512_ICL,AVX512_SPR",
}
#: ``native`` turns the pins off; anything else (or unset) keeps them.
SWITCH = "THESISLIB_DISPATCH"
# CPU flags (Linux /proc/cpuinfo names) the level needs
_LEVEL_FLAGS = ("avx", "avx2", "fma", "bmi1", "bmi2", "f16c", "movbe")
_MKL_COMPATIBLE = 3  # MKL_CBWR_COMPATIBLE in mkl_service.h; MKL_CBWR_BRANCH = 1 asks for the branch
_state = {"applied": False, "overridden": set(), "late": [], "reported": False}


def enabled() -> bool:
    """Whether the pins are on (``THESISLIB_DISPATCH`` is not ``native``)."""
    return os.environ.get(SWITCH, "").strip().lower() != "native"


def cpu() -> dict:
    """``{"model", "arch", "flags"}`` of this machine's CPU (flags: one sorted, space-separated string from
    ``/proc/cpuinfo``; empty elsewhere)."""
    model, flags = "", []
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                key, _, value = (part.strip() for part in line.partition(":"))
                if key == "model name" and not model:
                    model = value
                elif key in ("flags", "Features") and not flags:
                    flags = sorted(value.split())
                elif not key and model and flags:
                    break  # the first processor's block is enough
    except OSError:
        pass
    return {"model": model or platform.processor(), "arch": platform.machine(), "flags": " ".join(flags)}


def level_holds(info: dict | None = None) -> bool | None:
    """Whether this CPU is at least x86-64-v3: True, False, or None when its flags cannot be read."""
    info = cpu() if info is None else info
    if info["arch"].lower() not in ("x86_64", "amd64"):
        return False
    if not info["flags"]:
        return None
    return all(f in info["flags"].split() for f in _LEVEL_FLAGS)


def apply() -> None:
    """Set :data:`PINS` in ``os.environ`` (overriding what was there), once per process, unless
    ``THESISLIB_DISPATCH=native``. Pins a library has already read are noted (:func:`problems`)."""
    if _state["applied"] or not enabled():
        return
    _state["applied"] = True
    if platform.machine().lower() not in ("x86_64", "amd64"):  # the pins name x86 code paths: nothing to pin
        if _main_process():
            report(quick=True)
        return
    for key, value in PINS.items():
        if os.environ.get(key) != value:
            _state["overridden"].add(key)
            os.environ[key] = value
    if "numpy" in sys.modules and {"OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES"} & _state["overridden"]:
        _state["late"].append("numpy")  # it loaded before the pins: it keeps the CPU's own choice
    if "torch" in sys.modules:
        pin_torch()
    if _main_process():  # one line at start, in the main process only
        report(quick=True)


def _main_process() -> bool:
    import multiprocessing

    return multiprocessing.parent_process() is None


def _mkl():
    """torch's MKL (linked into libtorch_cpu), or None."""
    try:
        import torch

        return ctypes.CDLL(os.path.join(os.path.dirname(torch.__file__), "lib", "libtorch_cpu.so"))
    except (OSError, ImportError):
        return None


def _mkl_branch(lib) -> int | None:
    try:
        get = lib.mkl_serv_cbwr_get
    except AttributeError:
        return None
    get.restype, get.argtypes = ctypes.c_int, [ctypes.c_int]
    return int(get(1))


def pin_torch() -> None:
    """The pins torch takes at run time: oneDNN off (convolutions through ATen + MKL), MKL's
    reproducible branch if MKL_CBWR came too late. Called by :mod:`thesislib.manifold` on import."""
    if not enabled():
        return
    import torch

    torch.backends.mkldnn.enabled = False
    lib = _mkl()
    if lib is not None and _mkl_branch(lib) not in (None, _MKL_COMPATIBLE):
        try:
            lib.mkl_serv_cbwr_set.argtypes = [ctypes.c_int]
            lib.mkl_serv_cbwr_set(_MKL_COMPATIBLE)
        except AttributeError:
            pass


def settings() -> dict:
    """What decides the numbers in this process: the pins asked for and what each library runs."""
    out = {"pins": dict(PINS) if enabled() else {}, "switch": os.environ.get(SWITCH) or None,
           "level": LEVEL, "level_holds": level_holds()}
    if "numpy" in sys.modules:
        try:
            from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

            out["numpy_simd"] = [f for f in __cpu_dispatch__ if __cpu_features__.get(f)]
        except ImportError:
            out["numpy_simd"] = None
        out["openblas"] = _openblas_core()
    if "torch" in sys.modules:
        import torch

        out["torch_capability"] = torch.backends.cpu.get_cpu_capability()
        out["torch_threads"] = torch.get_num_threads()
        out["onednn"] = bool(torch.backends.mkldnn.enabled)
        lib = _mkl()
        out["mkl_cbwr"] = {None: None, 1: "off", 2: "AUTO", _MKL_COMPATIBLE: "COMPATIBLE"}.get(
            _mkl_branch(lib) if lib is not None else None, "other")
    return out


def _openblas_core() -> str | None:
    """The core type numpy's OpenBLAS runs (threadpoolctl reads it), or None."""
    try:
        from threadpoolctl import threadpool_info

        libs = [lib for lib in threadpool_info() if lib.get("internal_api") == "openblas"]
    except Exception:  # threadpoolctl missing or a library it cannot read
        return None
    libs.sort(key=lambda lib: "numpy" not in (lib.get("filepath") or ""))  # numpy's own first
    return libs[0].get("architecture") if libs else None


def problems(now: dict | None = None) -> list[str]:
    """Where this process does not run the pinned code: one short phrase each (empty when all hold)."""
    if not enabled():
        return [f"{SWITCH}=native: the pins are off"]
    now = settings() if now is None else now
    out = []
    if now["level_holds"] is False:
        info = cpu()
        out.append(f"this CPU ({info['model'] or info['arch']}) is below {LEVEL} (AVX2 + FMA)")
    if now.get("openblas") not in (None, PINS["OPENBLAS_CORETYPE"]):
        out.append(f"numpy's OpenBLAS runs {now['openblas']} kernels, not {PINS['OPENBLAS_CORETYPE']}'s"
                   + (" (numpy was imported before thesislib)" if "numpy" in _state["late"] else ""))
    if now.get("numpy_simd") and any(f in now["numpy_simd"] for f in PINS["NPY_DISABLE_CPU_FEATURES"].split(",")):
        out.append("numpy runs its AVX-512 loops" + (" (numpy was imported before thesislib)"
                                                     if "numpy" in _state["late"] else ""))
    if now.get("torch_capability") not in (None, PINS["ATEN_CPU_CAPABILITY"].upper()):
        out.append(f"torch runs its {now['torch_capability']} kernels, not AVX2")
    if now.get("mkl_cbwr") not in (None, "COMPATIBLE"):
        out.append(f"MKL's reproducible branch is {now['mkl_cbwr']}, not COMPATIBLE")
    if now.get("onednn"):
        out.append("torch's oneDNN is on")
    return out


def report(stream=None, quick: bool = False) -> list[str]:
    """Print one line (to stderr) if the pins do not hold in this process, once; returns the problems.

    ``quick``: only what is known without asking the libraries (the CPU's level, numpy loaded before
    the pins), as :func:`apply` checks at import."""
    if quick:
        now = {"level_holds": level_holds()}
        if "numpy" in _state["late"]:
            now.update(openblas="the CPU's own", numpy_simd=PINS["NPY_DISABLE_CPU_FEATURES"].split(","))
        found = problems(now)
    else:
        found = problems()
    if found and enabled() and not _state["reported"]:
        _state["reported"] = True
        print(f"thesislib: results may differ from the book's: {'; '.join(found)}. Tests that will differ: "
              "tests/qd/test_regression.py, tests/test_dispatch.py (see thesislib.dispatch)",
              file=stream or sys.stderr)
    return found


def versions() -> dict:
    """Versions of the libraries whose code decides the numbers (those installed)."""
    from importlib import metadata

    out = {"python": platform.python_version()}
    for name in ("numpy", "scipy", "torch", "gpytorch", "mujoco", "pybullet", "box2d", "gymnasium"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def provenance() -> dict:
    """What a results file records about the machine: CPU model and flags, the pins and what each
    library ran, library versions, and the :func:`fingerprint` of those settings."""
    now = settings()
    return {"cpu": cpu(), "dispatch": now, "problems": problems(now), "versions": versions(),
            "fingerprint": fingerprint(now)}


def fingerprint(now: dict | None = None) -> str:
    """12 hex digits naming the settings that decide the numbers (pins, what runs, library versions);
    two processes with the same fingerprint on CPUs at the level compute the same bits."""
    now = settings() if now is None else now
    keys = ("pins", "level", "level_holds", "numpy_simd", "openblas", "torch_capability", "mkl_cbwr", "onednn")
    blob = json.dumps({"settings": {k: now.get(k) for k in keys}, "versions": versions()}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


def main(argv: list[str] | None = None) -> int:
    """``python -m thesislib dispatch``: the pins as ``KEY=VALUE`` words (for ``env $(...)``);
    ``--status``: this process' settings and problems as JSON."""
    argv = sys.argv[1:] if argv is None else argv
    if "--status" in argv:
        import numpy  # noqa: F401  (load them, pinned, to read what they run)
        import torch  # noqa: F401

        pin_torch()
        print(json.dumps(provenance(), indent=1))
        return 0
    print(" ".join(f"{k}={v}" for k, v in PINS.items()))
    return 0

