"""Every path of the project that README, the book's pages, the notebooks, docstrings, comments and
printed messages name exists (issue 42): a file moved without its mentions is caught here."""

from __future__ import annotations

import re

import pytest

from thesislib.paths import REPO_ROOT

#: where the project's own paths are named for readers
SCANNED = (["README.md", "Makefile", "_config.yml", "_toc.yml", "environment.txt"]
           + [f"{d}/**/*{ext}" for d in ("notebooks", "book", "thesislib", "benchmarks", ".ci", "docs")
              for ext in (".md", ".py", ".cpp", ".txt", "")])
#: a path starts at one of the project's top-level folders
NAMED = re.compile(r"(?<![\w/.-])((?:\.ci|tests|thesislib|book|notebooks|benchmarks|docs)/[\w./-]*\w)(?![\w*<{])")
#: what a documented command writes (``--out FILE``) need not exist before it runs
OUTPUT = re.compile(r"--(?:out|runs)[ =]$")
#: gymnasium ids are registered as ``thesislib/Name-v0``, not files
GYM_ID = re.compile(r"^thesislib/[A-Z]\w*-v\d+$")


def _scanned_files() -> list:
    seen = {}
    for pattern in SCANNED:
        for path in REPO_ROOT.glob(pattern):
            if path.is_file() and "_build" not in path.parts and ".venv" not in path.parts \
                    and path.suffix not in (".so", ".pyc", ".png", ".json", ".npz"):
                seen[path] = None
    return sorted(seen)


def _exists(name: str) -> bool:
    path = REPO_ROOT / name
    if path.exists():
        return True
    # a page of the table of contents, a module named without its suffix, a compiled extension
    return any(path.with_name(path.name + ext).exists() for ext in (".md", ".ipynb", ".py")) or \
        any(path.parent.glob(path.name + ".*")) if path.parent.is_dir() else False


def named_paths() -> dict[str, list[str]]:
    """``{path named: [files naming it, ...]}`` over :data:`SCANNED`, outputs and gym ids left out."""
    named: dict[str, list[str]] = {}
    for file in _scanned_files():
        text = file.read_text(encoding="utf-8", errors="replace")
        for m in NAMED.finditer(text):
            name = m.group(1).rstrip(".")
            if GYM_ID.match(name) or OUTPUT.search(text[max(0, m.start() - 8):m.start()]):
                continue
            named.setdefault(name, []).append(str(file.relative_to(REPO_ROOT)))
    return named


def test_the_scan_finds_the_projects_paths():
    """The scan is not vacuous: it sees mentions of files that exist and recognises a moved one."""
    named = named_paths()
    assert len(named) > 40 and "tests/envs/test_lean_engine.py" in named
    assert "thesislib/envs/build_compiled.py" in named and _exists("notebooks/ch5_policy_manifold_search")
    assert not _exists("tests/test_lean_engine.py") and not _exists("tests/test_qd_regression.py")


def test_every_path_the_project_names_exists():
    missing = {name: files for name, files in named_paths().items() if not _exists(name)}
    if missing:
        pytest.fail("paths named but missing (moved or misspelt): "
                    + "; ".join(f"{name} (in {', '.join(sorted(set(files)))})"
                                for name, files in sorted(missing.items())))
