"""Each Box2D task is declared once and both of its engines use that declaration; the registry repeats no size.

The episodes themselves are compared bit for bit by test_lean_engine.py and
tests/qd/test_regression.py; these tests check the layout that keeps them so.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest

from thesislib.envs import bipeds, lean_bipeds, registry, striker2d
from thesislib.envs.biped_tasks import KickerTask, WalkerTask
from thesislib.envs.registry import ENVIRONMENTS, class_of
from thesislib.envs.striker2d_task import Striker2DTask

ENVS = Path(registry.__file__).parent
#: task class -> its engines' classes (gymnasium, lean)
ENGINES = {WalkerTask: (bipeds.WalkerEnv, lean_bipeds.LeanWalker),
           KickerTask: (bipeds.KickerEnv, lean_bipeds.LeanKicker),
           Striker2DTask: (striker2d.Striker2DEnv, striker2d.LeanStriker2D)}
TASK_MODULES = ("biped_tasks", "striker2d_task")
ENGINE_MODULES = ("bipeds", "lean_bipeds", "striker2d")


def _task_names(task: type) -> set[str]:
    """Public names the task (or a task base class) declares: constants and rules."""
    return {name for klass in task.__mro__ if klass.__module__.endswith(TASK_MODULES)
            for name in vars(klass) if not name.startswith("_")}


@pytest.mark.parametrize("task", ENGINES, ids=lambda t: t.__name__)
def test_both_engines_inherit_the_task_and_redefine_none_of_it(task):
    for engine in ENGINES[task]:
        assert issubclass(engine, task), engine
        for klass in engine.__mro__:
            if klass.__module__.endswith(ENGINE_MODULES):
                again = _task_names(task) & set(vars(klass))
                assert not again, f"{klass.__name__} redefines {sorted(again)} of {task.__name__}"
        for name in _task_names(task):
            assert inspect.getattr_static(engine, name) is inspect.getattr_static(task, name), (engine, name)


@pytest.mark.parametrize("task", ENGINES, ids=lambda t: t.__name__)
def test_the_registry_names_the_engines_of_one_task(task):
    for info in ENVIRONMENTS.values():
        if issubclass(class_of(info), task):
            assert (class_of(info), class_of(info, "lean")) == ENGINES[task], info.name


def test_one_pattern_for_every_lean_class():
    """A lean class is its task plus the lean engine: never a subclass of a gymnasium environment."""
    for task, (gymnasium_engine, lean) in ENGINES.items():
        assert issubclass(gymnasium_engine, gym.Env) and not issubclass(lean, gym.Env), lean
        assert lean.__mro__[1] is task and gymnasium_engine.__mro__[1] is task
        assert callable(lean.episode)
        assert getattr(lean, "reference", gymnasium_engine) is gymnasium_engine  # whose terrain it replays


def test_no_task_constant_is_written_in_an_engine_module():
    """The numbers that define a task (its limits, scales, starts, sizes) live in its task module."""
    for name in ENGINE_MODULES:
        source = (ENVS / f"{name}.py").read_text(encoding="utf-8")
        for number in ("2.5e-7", "0.009", "1.0 / 3.0", "0x0005", "TERRAIN_STEP * 95", "(50.0, 25.0)",
                       "-0.465", "6.2,", "obs_dim, act_dim ="):
            assert number not in source, f"{name}.py: {number}"


def _private_reads(path: Path) -> list[str]:
    """``module._name`` reads and ``from .module import _name`` imports of another thesislib module's private name."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    modules, found = set(), []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("thesislib")):
            for alias in node.names:
                if alias.name.startswith("_") and not alias.name.startswith("__"):
                    found.append(f"from {node.module} import {alias.name}")
                elif node.module is None or node.module in ("thesislib", "thesislib.envs"):
                    modules.add(alias.asname or alias.name)  # from . import bipeds
        elif isinstance(node, ast.Import):
            modules |= {a.asname or a.name for a in node.names if a.name.startswith("thesislib")}
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in modules
                and node.attr.startswith("_") and not node.attr.startswith("__")):
            found.append(f"{node.value.id}.{node.attr}")
    return found


@pytest.mark.parametrize("name", TASK_MODULES + ENGINE_MODULES + ("registry",))
def test_no_module_reads_another_modules_private_names(name):
    assert _private_reads(ENVS / f"{name}.py") == []


def test_the_registry_holds_no_size_and_reads_them_from_the_classes():
    fields = {f.name for f in dataclasses.fields(registry.EnvInfo)}
    assert not fields & {"obs_dim", "act_dim", "dt"}
    for info in ENVIRONMENTS.values():
        cls = class_of(info)
        assert (info.obs_dim, info.act_dim) == (cls.obs_dim, cls.act_dim), info.name
        if info.dt_given is None:
            assert info.dt == cls.dt, info.name
        else:
            assert not hasattr(cls, "dt"), f"{info.name}: the class declares dt, the registry need not"
    assert ENVIRONMENTS["walker"].dt == 1 / 50 and ENVIRONMENTS["striker2d"].dt == 1 / 25  # the values recorded


def test_the_registry_table_matches_the_classes():
    rows = [line.split() for line in registry.__doc__.splitlines()]
    rows = {r[0]: tuple(int(v.replace(",", "")) for v in r[-3:]) for r in rows if r and r[0] in ENVIRONMENTS}
    assert set(rows) == set(ENVIRONMENTS)
    for name, (obs, act, cells) in rows.items():
        cls = class_of(ENVIRONMENTS[name])
        assert (cls.obs_dim, cls.act_dim, cls.descriptor.n_cells) == (obs, act, cells), name


def test_looking_up_an_environment_imports_no_simulator(repo):
    code = ("import sys; from thesislib.envs.registry import env_info; env_info('walker'); env_info('striker2d'); "
            "print(sorted(m for m in sys.modules if m.startswith(('Box2D', 'thesislib.envs.b', "
            "'thesislib.envs.lean', 'thesislib.envs.striker2d', 'pybullet'))))")
    out = subprocess.run([sys.executable, "-c", code], cwd=repo, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "[]"

