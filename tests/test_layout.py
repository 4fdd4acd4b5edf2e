"""The library's layout: an import graph without circles, layers that import only downwards.

The graph is read from the source (every ``import`` and ``from ... import`` of a thesislib module,
at module level *and* inside functions), not by importing modules in some order: a circle held
together by a function-level import is still a circle here.
"""

from __future__ import annotations

import ast
import re

import pytest

from thesislib.paths import REPO_ROOT

PACKAGE = REPO_ROOT / "thesislib"

#: the only function-level imports of thesislib modules, each with its reason
LAZY = {
    ("thesislib.envs.gym_envs", "thesislib.envs.mujoco_pictures"):
        "drawing a frame loads matplotlib; registering the gymnasium ids must not",
    ("thesislib.envs.engine_check", "thesislib.envs.compiled_box2d"):
        "the compiled engine loads its extension on import: check_extension puts a new build in its place first",
}

#: the only modules that import a module named by a string, each with its reason
BY_NAME = {
    "thesislib": "the package loads its submodules on first attribute access (a cheap `import thesislib`)",
    "thesislib.envs.registry": "an environment is registered as 'package.module:Class', so that Box2D and PyBullet "
                               "load only for the task that runs, and a reader's own environment "
                               "registers the same way",
}

#: the top-level parts of thesislib, lowest first: each may import only those before it (issue 42).
#: The utilities (one concept each, no thesislib import but among themselves) sit below everything.
TOP_LAYERS = (("thesislib.dispatch", "thesislib.paths", "thesislib.files", "thesislib.interrupts", "thesislib.scale",
               "thesislib.seeding", "thesislib.tables", "thesislib.plotting", "thesislib.output_lint",
               "thesislib.policies"),
              ("thesislib.gp", "thesislib.envs", "thesislib.manifold"),
              ("thesislib.evaluation",),
              ("thesislib.informed", "thesislib.qd", "thesislib.claims"),
              ("thesislib.cli", "thesislib.examples", "thesislib.__main__"))

#: quality-diversity layers, lowest first: each may import only the ones before it
QD_LAYERS = ("thesislib.qd.core", "thesislib.qd.methods", "thesislib.qd.io", "thesislib.qd.studies")


def _modules() -> dict[str, ast.Module]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(REPO_ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = (ast.parse(path.read_text(encoding="utf-8")), path.name == "__init__.py")
    return out


MODULES = _modules()


def _targets(module: str, is_package: bool, node) -> list[str]:
    """The thesislib modules one import statement names."""
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    else:
        base = module.split(".") if is_package else module.split(".")[:-1]
        if node.level:
            base = base[:len(base) - (node.level - 1)]
            target = ".".join(base + ([node.module] if node.module else []))
        else:
            target = node.module
        names = [f"{target}.{a.name}" if f"{target}.{a.name}" in MODULES else target for a in node.names]
    return [n for n in names if n in MODULES]


def _module_level(statements) -> set[int]:
    """The statements that run at import: the module's own, and those inside its top-level try / if blocks."""
    out = set()
    for node in statements:
        out.add(id(node))
        if isinstance(node, (ast.Try, ast.If)):
            inner = list(node.body) + list(node.orelse) + list(getattr(node, "finalbody", []))
            for handler in getattr(node, "handlers", []):
                inner += handler.body
            out |= _module_level(inner)
    return out


def edges() -> tuple[set[tuple[str, str]], set[tuple[str, str]]]:
    """``(module-level edges, function-level edges)`` between thesislib modules."""
    top, nested = set(), set()
    for name, (tree, is_package) in MODULES.items():
        body = _module_level(tree.body)
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for target in _targets(name, is_package, node):
                    if target != name:
                        (top if id(node) in body else nested).add((name, target))
    return top, nested


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_import_graph_has_no_circle():
    top, nested = edges()
    graph: dict[str, set[str]] = {}
    for a, b in top | nested:
        graph.setdefault(a, set()).add(b)
    assert _cycles(graph) == []


def test_the_circle_finder_finds_a_circle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_function_level_imports_are_only_the_listed_lazy_ones():
    _, nested = edges()
    assert nested == set(LAZY), "a thesislib module imported inside a function: import it at the top " \
                                "(or, for a heavy optional dependency, list it in LAZY with its reason)"


def _layer(module: str) -> int | None:
    for i, prefix in enumerate(QD_LAYERS):
        if module == prefix or module.startswith(prefix + "."):
            return i
    return None


@pytest.mark.parametrize("layer", QD_LAYERS)
def test_quality_diversity_layers_import_only_downwards(layer):
    top, nested = edges()
    level = QD_LAYERS.index(layer)
    upward = sorted((a, b) for a, b in top | nested if _layer(a) == level and (_layer(b) or 0) > level)
    assert upward == []


def test_nothing_below_the_quality_diversity_package_imports_it():
    """envs, manifold, gp, evaluation, claims... are used by qd, never the other way round."""
    top, nested = edges()
    above = ("thesislib.qd", "thesislib.cli", "thesislib.__main__")
    wrong = sorted((a, b) for a, b in top | nested if b.startswith("thesislib.qd") and not a.startswith(above))
    assert wrong == []


def test_one_atomic_writer():
    """Only thesislib.files replaces files (os.replace / tempfile): every writer goes through it."""
    offenders = []
    for name, (tree, _) in MODULES.items():
        if name == "thesislib.files":
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and node.attr in ("replace", "rename", "mkstemp", "NamedTemporaryFile") \
                    and isinstance(node.value, ast.Name) and node.value.id in ("os", "tempfile"):
                offenders.append(f"{name}: {node.value.id}.{node.attr}")
    assert offenders == []


def test_one_signal_mechanism():
    """Only thesislib.interrupts installs SIGINT / SIGTERM handlers (pool workers ignore SIGINT there too)."""
    offenders = sorted(name for name, (tree, _) in MODULES.items()
                       if name not in ("thesislib.interrupts", "thesislib.evaluation.pool")
                       and any(isinstance(n, ast.Attribute) and n.attr == "signal" and isinstance(n.value, ast.Name)
                               and n.value.id == "signal" for n in ast.walk(tree)))
    assert offenders == []


def _part(module: str) -> str:
    """The top-level part of thesislib a module belongs to (``thesislib.qd.core.loop`` -> ``thesislib.qd``)."""
    return ".".join(module.split(".")[:2])


def _top_layer(module: str) -> int:
    part = _part(module)
    for i, layer in enumerate(TOP_LAYERS):
        if part in layer:
            return i
    raise AssertionError(f"{part} is in no layer of TOP_LAYERS: place it there")


def test_the_top_level_parts_import_without_a_circle_and_only_downwards():
    """Between thesislib's top-level parts (packages and modules) the graph has no circle; the evaluation
    package sits above the environments and below the searches."""
    top, nested = edges()
    parts = {(_part(a), _part(b)) for a, b in top | nested if _part(a) != _part(b) and _part(a) != "thesislib"}
    graph: dict[str, set[str]] = {}
    for a, b in parts:
        graph.setdefault(a, set()).add(b)
    assert _cycles(graph) == []
    upward = sorted((a, b) for a, b in parts if _top_layer(b) > _top_layer(a))
    assert upward == []
    assert ("thesislib.qd", "thesislib.evaluation") in parts and ("thesislib.evaluation", "thesislib.envs") in parts
    assert not any(a == "thesislib.envs" and b == "thesislib.evaluation" for a, b in parts)


def test_no_private_name_is_imported_from_another_module():
    """A name with a leading underscore is its module's own: no other thesislib module imports it."""
    offenders = []
    for name, (tree, is_package) in MODULES.items():
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and _targets(name, is_package, node):
                folder = PACKAGE.parent.joinpath(*name.split(".")[:None if is_package else -1])
                offenders += [f"{name}: {a.name} from {node.module or '.'}" for a in node.names
                              if a.name.startswith("_") and not a.name.startswith("__")
                              and not any(folder.glob(a.name + ".*"))]  # a private submodule is its package's
    assert offenders == []


def _docstrings(tree) -> set[int]:
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body and \
                isinstance(node.body[0], ast.Expr) and isinstance(node.body[0].value, ast.Constant):
            out.add(id(node.body[0].value))
    return out


#: a line of code that imports thesislib
CODE_IMPORT = re.compile(r"(?:^|;)\s*(?:from|import)\s+thesislib\b", re.MULTILINE)


def test_no_thesislib_module_is_imported_from_a_string():
    """No code string runs ``import thesislib...`` (a child process gets a function to run instead), and
    ``importlib.import_module`` appears only where :data:`BY_NAME` says why."""
    offenders = []
    for name, (tree, _) in MODULES.items():
        docs = _docstrings(tree)
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs \
                    and CODE_IMPORT.search(node.value):
                offenders.append(f"{name}: {node.value[:60]!r}")
            if isinstance(node, ast.Attribute) and node.attr == "import_module" and name not in BY_NAME:
                offenders.append(f"{name}: importlib.import_module")
    assert offenders == []


def test_the_string_import_finder_finds_one():
    assert CODE_IMPORT.search("import sys\nfrom thesislib.envs.engine_check import self_check\n")
    assert CODE_IMPORT.search("import numpy; import thesislib.manifold")
    assert not CODE_IMPORT.search("python -m thesislib chapter5 --run")
