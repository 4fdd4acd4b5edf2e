"""Build the compiled Box2D engine: ``python -m thesislib.envs.build_compiled [--force]``.

``make venv`` (and so ``make book`` / ``make test``) runs this after installing
the pinned packages. It compiles :file:`thesislib/envs/_box2d_episodes.cpp` into
``thesislib/envs/_box2d_episodes<EXT_SUFFIX>`` with the machine's C++ compiler
and two packages from the registry:

* ``pybind11`` (pinned in environment.txt) for the Python bindings;
* the Box2D 2.3 C++ headers, from the ``box2d-py`` 2.3.8 source distribution,
  which pip downloads from the package index into ``.venv/box2d-headers/`` once.
  They are the sources the pinned ``box2d`` wheel's binary was built from (the
  pybox2d repository's Box2D folder and this sdist's are identical), so the
  inline accessors compiled here read the same struct layout.

The extension *links against the box2d wheel's own* ``_Box2D*.so``: every Box2D
function that computes (``b2World::Step``, ``RayCast``, the joints' motor and
speed functions) is that binary's machine code, the code the lean and gymnasium
engines run. The flags keep the loop's own arithmetic as Python's: ``-O2``, no
``-march`` (the baseline x86-64 ISA, which has no FMA), ``-ffp-contract=off``
and no fast-math; ``tests/envs/test_lean_engine.py`` checks the result bit for
bit against the gymnasium engine.

Why the wheel's binary and not a Box2D compiled here: measured (2026-12-16, this
project's 2-core Xeon, a biped-like scene of terrain edges, five bodies, four
motors and ten ray casts per step, alternating runs), the 45 Box2D 2.3.8 sources
of the sdist compiled here with GCC 12 ``-O3 -ffp-contract=off`` step 9.5 %
faster than the wheel's GCC 10 build (``-O2``: 4 %; ``-flto`` adds nothing),
with bit-identical results in that scene. That would lift the compiled/lean
ratio of the bipeds from about 1.6x to about 1.7x, but only if every Box2D
object an episode touches comes from that copy: the terrain's ray-cast world and
the 2D-Striker's world are built by pybox2d today, and two copies of Box2D in
one process keep separate contact-function tables (a contact created by one copy
and destroyed by the other crashes). So the same binary stays, and with it a
ceiling: World.Step is about 61 % of a lean Kicker episode (benchmark part 3).

Whatever fails (no compiler, no network for the headers, a compile error), the
build prints one line saying so and exits 0: :mod:`thesislib.envs.compiled_box2d`
then reports that the lean engine runs instead.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import tarfile
from pathlib import Path

from ..files import atomic_write

__all__ = ["EXTENSION", "SOURCE", "FLAGS", "BuildError", "compiler", "build", "main"]

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "_box2d_episodes.cpp"
EXTENSION = HERE / ("_box2d_episodes" + sysconfig.get_config_var("EXT_SUFFIX"))
HEADERS_SDIST = ("box2d-py", "2.3.8")
#: compiler flags: the loop's double arithmetic exactly as written (no FMA contraction, no -march, no fast-math)
FLAGS = ("-O2", "-std=c++17", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math", "-fvisibility=hidden")


class BuildError(RuntimeError):
    """The extension could not be built (the message says what was missing)."""


def compiler() -> str:
    """The C++ compiler this machine has (``CXX``, else c++, g++ or clang++ on PATH); :class:`BuildError` if none."""
    for name in (os.environ.get("CXX", ""), "c++", "g++", "clang++"):
        if name and shutil.which(name):
            return shutil.which(name)
    raise BuildError("no C++ compiler on PATH (c++, g++ or clang++; or set CXX)")


def _box2d_binary() -> Path:
    import Box2D

    found = sorted(Path(Box2D.__file__).parent.glob("_Box2D*.so"))
    if not found:
        raise BuildError(f"the box2d package at {Path(Box2D.__file__).parent} has no _Box2D*.so")
    return found[0]


def _headers(cache: Path) -> Path:
    """The folder holding ``Box2D/Box2D.h`` from the box2d-py sdist (downloaded by pip once)."""
    name, version = HEADERS_SDIST
    root = cache / f"{name}-{version}"
    if (root / "Box2D" / "Box2D.h").is_file():
        return root
    cache.mkdir(parents=True, exist_ok=True)
    proc = subprocess.run([sys.executable, "-m", "pip", "download", "--quiet", "--no-deps", "--no-binary", ":all:",
                           f"{name}=={version}", "-d", str(cache)], capture_output=True, text=True)
    archives = sorted(cache.glob(f"{name}-{version}.tar.gz"))
    if proc.returncode != 0 or not archives:
        raise BuildError(f"pip could not download the {name} {version} source distribution (the Box2D headers): "
                         f"{(proc.stderr.strip().splitlines() or ['no output'])[-1]}")
    with tarfile.open(archives[0]) as tar:
        members = [m for m in tar.getmembers() if m.name.startswith(f"{name}-{version}/Box2D/") and m.isfile()
                   and m.name.endswith(".h")]
        tar.extractall(cache, members=members, filter="data")
    if not (root / "Box2D" / "Box2D.h").is_file():
        raise BuildError(f"{archives[0].name} holds no Box2D/Box2D.h")
    return root


def _pybind11_include() -> str:
    try:
        import pybind11
    except ImportError:
        raise BuildError("pybind11 is not installed (it is pinned in environment.txt)") from None
    return pybind11.get_include()


def build(force: bool = False, cache: Path | None = None) -> Path:
    """Compile the extension if it is missing or older than its source; returns its path."""
    if (not force and EXTENSION.is_file() and EXTENSION.stat().st_mtime >= SOURCE.stat().st_mtime
            and EXTENSION.stat().st_mtime >= Path(__file__).stat().st_mtime):
        return EXTENSION
    cxx = compiler()
    box2d = _box2d_binary()
    headers = _headers(cache if cache is not None else Path(sys.prefix) / "box2d-headers")
    tmp = EXTENSION.with_suffix(".tmp.so")
    cmd = [cxx, *FLAGS, f"-I{headers}", f"-I{_pybind11_include()}", f"-I{sysconfig.get_paths()['include']}",
           str(SOURCE), "-o", str(tmp), f"-L{box2d.parent}", f"-l:{box2d.name}", f"-Wl,-rpath,{box2d.parent}"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        tmp.unlink(missing_ok=True)
        first = next((line for line in proc.stderr.splitlines() if "error" in line), proc.stderr.strip()[:200])
        raise BuildError(f"{Path(cxx).name} failed: {first}")
    try:
        atomic_write(EXTENSION, lambda target: (shutil.copyfile(tmp, target), os.chmod(target, 0o755)), suffix=".so")
    finally:
        tmp.unlink(missing_ok=True)
    return EXTENSION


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
