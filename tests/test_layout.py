"""The library's layout: an import graph without circles, layers that import only downwards.

The graph is read from the source (every ``import`` and ``from ... import`` of a thesislib module,
at module level *and* inside functions), not by importing modules in some order: a circle held
together by a function-level import is still a circle here.
"""

from __future__ import annotations

import ast

import pytest

from thesislib.paths import REPO_ROOT

PACKAGE = REPO_ROOT / "thesislib"

#: the only function-level imports of thesislib modules, each with its reason
LAZY = {
    ("thesislib.envs.gym_envs", "thesislib.envs.mujoco_pictures"):
        "drawing a frame loads matplotlib; registering the gymnasium ids must not",
}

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
                       if name not in ("thesislib.interrupts", "thesislib.pool")
                       and any(isinstance(n, ast.Attribute) and n.attr == "signal" and isinstance(n.value, ast.Name)
                               and n.value.id == "signal" for n in ast.walk(tree)))
    assert offenders == []
