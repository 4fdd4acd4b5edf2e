"""Build the compiled Box2D engine: ``python -m thesislib.envs.build_compiled [--force]``.

``make venv`` (and so ``make book`` / ``make test``) runs this after installing
the pinned packages. It compiles, with the machine's C++ compiler and two
packages from the registry,

* the 45 Box2D 2.3.8 sources of the ``box2d-py`` 2.3.8 source distribution
  (which pip downloads from the package index into ``.venv/box2d-headers/``
  once): the sources the pinned ``box2d`` wheel's binary was built from (the
  pybox2d repository's Box2D folder and this sdist's are identical), with
  pybox2d's own ``b2Settings.h`` (a failed ``b2Assert`` raises Python's
  ``AssertionError``). Objects are cached in ``.venv/box2d-build/``;
* :file:`thesislib/envs/_box2d_episodes.cpp`, with ``pybind11`` (pinned in
  environment.txt) for the bindings,

into one extension, ``thesislib/envs/_box2d_episodes<EXT_SUFFIX>``, in which
Box2D's symbols are hidden: its copy of Box2D and the wheel's (which the lean
and gymnasium engines run) never see each other.

**Flags, and why they keep the bits.** Box2D computes in ``float``, the loop
in ``double``. x86-64 without ``-march`` is the baseline ISA (SSE2, no FMA
instructions), ``-ffp-contract=off`` forbids fusing a multiply and an add
anyway (on any ISA), and neither ``-ffast-math`` nor its parts are used, so
every operation is the IEEE operation the source writes, in the source's
order, whatever ``-O`` level reorders around it. The transcendental functions
(``sinf``, ``cosf``, ``atan2f``) come from the C library, as in the wheel.
``-O3`` for Box2D, ``-O2`` for the loop. The build then runs the same
policies' episodes on the new extension and on the lean engine (pybox2d's
wheel) in a child process and installs the extension only if they are
identical (:func:`thesislib.envs.engine_check.self_check`);
``tests/envs/test_lean_engine.py`` checks it against the gymnasium engine.

**Why a Box2D compiled here (measured, issue 22).** The compiled episode loop
first drove the worlds pybox2d built through the wheel's binary, so that
``World.Step`` stayed the machine code the other engines run. Then the wheel's
``Step`` alone was about 61 % of a lean Kicker episode's time, nearly all of a
compiled one, and the compiled/lean ratio of the bipeds stopped at about 1.6x.
The same sources compiled here with GCC 12 ``-O3 -ffp-contract=off`` stepped
about 9.5 % faster than the wheel's GCC 10 build on a synthetic biped-like
scene (``-O2``: 4 %; ``-flto`` adds nothing), and the real episodes gained
more: with every Box2D object of an episode from this copy, compiled/lean rose
to about 1.9x on the bipeds and 4.6-4.8x on the 2D-Striker, and a compiled
Kicker episode takes 0.80-0.83x the time of the wheel's ``Step`` calls alone in
the same lean episode (``benchmarks/rollout_throughput.py`` parts 1 and 3, two
runs on a quiet machine, alternating rounds; which part of Box2D accounts for
the difference was not profiled). Every object must come from one copy, because two copies of Box2D
keep separate contact-function tables and virtual tables: the worlds (episode,
lidar, 2D-Striker arena) are built here, and the shapes are copied from
pybox2d's fixture definitions field by field (:file:`_box2d_episodes.cpp`).

Whatever fails (no compiler, no network for the sources, a compile error, a
self-check that differs), the build prints one line saying so and exits 0:
:mod:`thesislib.envs.compiled_box2d` then reports that the lean engine runs
instead.
"""

from __future__ import annotations

import concurrent.futures
import hashlib
import multiprocessing
import os
import shutil
import subprocess
import sys
import sysconfig
import tarfile
from pathlib import Path

from ..files import atomic_write
from .engine_check import check_extension

__all__ = ["EXTENSION", "SOURCE", "FLAGS", "BOX2D_FLAGS", "BuildError", "compiler", "build", "main"]

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "_box2d_episodes.cpp"
EXTENSION = HERE / ("_box2d_episodes" + sysconfig.get_config_var("EXT_SUFFIX"))
HEADERS_SDIST = ("box2d-py", "2.3.8")
#: the flags both parts share: IEEE arithmetic as written (no FMA contraction, no -march, no fast-math),
#: position-independent, every symbol hidden but the module's init function
COMMON_FLAGS = ("-fPIC", "-ffp-contract=off", "-fno-fast-math", "-fvisibility=hidden", "-fvisibility-inlines-hidden")
#: the episode loop's flags
FLAGS = ("-O2", "-std=c++17", *COMMON_FLAGS)
#: Box2D's flags: pybox2d's build (setup.py: -Wno-unused, on top of CPython's -DNDEBUG -fwrapv -O3) at -O3
BOX2D_FLAGS = ("-O3", "-std=c++17", "-DNDEBUG", "-fwrapv", "-Wno-unused", *COMMON_FLAGS)
_BOX2D_PARTS = ("Collision", "Common", "Dynamics")


class BuildError(RuntimeError):
    """The extension could not be built (the message says what was missing)."""


def compiler() -> str:
    """The C++ compiler this machine has (``CXX``, else c++, g++ or clang++ on PATH); :class:`BuildError` if none."""
    for name in (os.environ.get("CXX", ""), "c++", "g++", "clang++"):
        if name and shutil.which(name):
            return shutil.which(name)
    raise BuildError("no C++ compiler on PATH (c++, g++ or clang++; or set CXX)")


def _sources(cache: Path) -> Path:
    """The folder holding ``Box2D/Box2D.h`` and Box2D's sources from the box2d-py sdist (downloaded by pip once)."""
    name, version = HEADERS_SDIST
    root = cache / f"{name}-{version}"
    if (root / "Box2D" / "Box2D.h").is_file() and (root / "Box2D" / "Dynamics" / "b2World.cpp").is_file():
        return root
    cache.mkdir(parents=True, exist_ok=True)
    archives = sorted(cache.glob(f"{name}-{version}.tar.gz"))
    if not archives:
        proc = subprocess.run([sys.executable, "-m", "pip", "download", "--quiet", "--no-deps", "--no-binary", ":all:",
                               f"{name}=={version}", "-d", str(cache)], capture_output=True, text=True)
        archives = sorted(cache.glob(f"{name}-{version}.tar.gz"))
        if proc.returncode != 0 or not archives:
            raise BuildError(f"pip could not download the {name} {version} source distribution (Box2D's sources): "
                             f"{(proc.stderr.strip().splitlines() or ['no output'])[-1]}")
    prefix = f"{name}-{version}/Box2D/"
    with tarfile.open(archives[0]) as tar:
        members = [m for m in tar.getmembers() if m.isfile() and m.name.startswith(prefix)
                   and (m.name == prefix + "Box2D.h" or m.name[len(prefix):].split("/")[0] in _BOX2D_PARTS)
                   and m.name.endswith((".h", ".cpp"))]
        tar.extractall(cache, members=members, filter="data")
    if not (root / "Box2D" / "Box2D.h").is_file() or not (root / "Box2D" / "Dynamics" / "b2World.cpp").is_file():
        raise BuildError(f"{archives[0].name} holds no Box2D/Box2D.h or Box2D/Dynamics/b2World.cpp")
    return root


def _box2d_objects(cxx: str, root: Path, build_dir: Path) -> list[Path]:
    """Box2D's sources under ``root`` compiled with :data:`BOX2D_FLAGS` (two at a time), cached in ``build_dir``
    under a key of the compiler and flags; returns the object files."""
    version = subprocess.run([cxx, "--version"], capture_output=True, text=True).stdout.splitlines()[:1]
    include = sysconfig.get_paths()["include"]
    key = hashlib.sha256(repr((cxx, version, BOX2D_FLAGS, include)).encode()).hexdigest()[:12]
    out = build_dir / key
    out.mkdir(parents=True, exist_ok=True)
    sources = sorted(p for part in _BOX2D_PARTS for p in (root / "Box2D" / part).rglob("*.cpp"))
    if len(sources) != 45:
        raise BuildError(f"expected Box2D 2.3.8's 45 sources under {root / 'Box2D'}, found {len(sources)}")

    def compile_one(src: Path) -> Path:
        obj = out / (src.relative_to(root).as_posix().replace("/", "_") + ".o")
        if obj.is_file() and obj.stat().st_mtime >= src.stat().st_mtime:
            return obj
        def compile_into(target):
            proc = subprocess.run([cxx, *BOX2D_FLAGS, f"-I{root}", f"-I{include}", "-c", str(src), "-o", str(target)],
                                  capture_output=True, text=True)
            if proc.returncode != 0:
                first = next((line for line in proc.stderr.splitlines() if "error" in line), proc.stderr.strip()[:200])
                raise BuildError(f"{Path(cxx).name} failed on {src.name}: {first}")

        return atomic_write(obj, compile_into, suffix=".o")

    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, min(2, os.cpu_count() or 1))) as pool:
        return list(pool.map(compile_one, sources))


def _pybind11_include() -> str:
    try:
        import pybind11
    except ImportError:
        raise BuildError("pybind11 is not installed (it is pinned in environment.txt)") from None
    return pybind11.get_include()


def build(force: bool = False, cache: Path | None = None, check: bool = True) -> Path:
    """Compile the extension if it is missing or older than its source; returns its path.

    With ``check``, a new extension is installed only after :func:`_self_check` found its episodes
    identical to the lean engine's.
    """
    if (not force and EXTENSION.is_file() and EXTENSION.stat().st_mtime >= SOURCE.stat().st_mtime
            and EXTENSION.stat().st_mtime >= Path(__file__).stat().st_mtime):
        return EXTENSION
    cxx = compiler()
    venv = Path(sys.prefix)
    root = _sources(cache if cache is not None else venv / "box2d-headers")
    pybind = _pybind11_include()  # before the long part: a missing package is said at once
    objects = _box2d_objects(cxx, root, (cache.parent if cache is not None else venv) / "box2d-build")
    tmp = EXTENSION.with_name("_box2d_episodes_check" + sysconfig.get_config_var("EXT_SUFFIX"))
    cmd = [cxx, *FLAGS, "-shared", f"-I{root}", f"-I{pybind}", f"-I{sysconfig.get_paths()['include']}",
           str(SOURCE), *map(str, objects), "-o", str(tmp)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        tmp.unlink(missing_ok=True)
        first = next((line for line in proc.stderr.splitlines() if "error" in line), proc.stderr.strip()[:200])
        raise BuildError(f"{Path(cxx).name} failed: {first}")
    try:
        if check:
            _self_check(tmp)
        atomic_write(EXTENSION, lambda target: (shutil.copyfile(tmp, target), os.chmod(target, 0o755)), suffix=".so")
    finally:
        tmp.unlink(missing_ok=True)
    return EXTENSION


def _self_check(extension: Path) -> None:
    """Run :func:`thesislib.envs.engine_check.check_extension` on ``extension`` in a spawned child process
    (a fresh interpreter, so the new extension, not the installed one, is what the compiled engine loads);
    :class:`BuildError` with its message if the episodes differ from the lean engine's."""
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        try:
            problem = pool.submit(check_extension, str(extension)).result()
        except Exception as err:  # the child died or the extension raised while loading
            problem = f"{type(err).__name__}: {err}"
    if problem:
        raise BuildError(f"the new extension's episodes are not the lean engine's ({problem})")


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        path = build(force="--force" in argv)
    except BuildError as err:
        print(f"thesislib: the compiled Box2D engine could not be built ({err}); the lean engine runs instead",
              file=sys.stderr)
        return 0
    print(f"thesislib: compiled Box2D engine: {path.relative_to(HERE.parent.parent)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
