"""Your own environment: registered from a module outside thesislib, searched in process and on workers."""

from __future__ import annotations

import json

import numpy as np
import pytest

from thesislib.envs.registry import ENVIRONMENTS, env_info, register_env, unregister_env
from thesislib.evaluation import evaluate
from thesislib.evaluation.pool import WorkerPool
from thesislib.manifold import TrainConfig
from thesislib.policies import init_uniform
from thesislib.qd import IsoEmitter, MapElites, RunConfig, make_run
from thesislib.seeding import make_rng


@pytest.fixture
def drifter():
    info = register_env("own-drifter", "own_env:Drifter", drag=0.3)
    yield info
    unregister_env("own-drifter")


def _same(a, b):
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_registration_reads_sizes_from_the_class(drifter):
    assert (drifter.obs_dim, drifter.act_dim, drifter.dt, drifter.kwargs) == (2, 2, 0.1, {"drag": 0.3})
    assert env_info("own-drifter") is drifter and drifter.policy.n_params == (3 * 32 + 33 * 32 + 33 * 2)


@pytest.mark.long  # seconds: out of make test-fast
def test_evaluate_map_elites_and_poms_in_process_and_on_a_pool_agree(drifter):
    P = init_uniform(drifter.policy, 30, make_rng(0, "own"))
    serial = evaluate("own-drifter", P)
    assert serial.n_failed == 0 and len(set(serial.cells)) > 5
    cfg = RunConfig(env="own-drifter", latent=4, hidden=16, sigma=0.1, n_init=30, batch_size=10,
                     iterations_per_loop=2, seed=1, train=TrainConfig(lr=1e-3, max_epochs=5, min_epochs=2, window=2))

    def map_elites(executor):
        me = MapElites("own-drifter", IsoEmitter(0.1), "fitness", batch_size=10, n_init=30, seed=2, executor=executor)
        me.run(3)
        return me.archive.elites()

    in_process_me, in_process_poms = map_elites(None), make_run(cfg).run_loops(1)
    with WorkerPool(2) as pool:
        pooled = evaluate("own-drifter", P, executor=pool)
        pooled_me, pooled_poms = map_elites(pool), make_run(cfg, pool).run_loops(1)
    assert all(a.same_as(b) for a, b in zip(serial.items, pooled.items))
    _same(in_process_me, pooled_me)
    _same(in_process_poms.archive.elites(), pooled_poms.archive.elites())
    assert json.dumps([e.to_dict() for e in in_process_poms.log]) == json.dumps([e.to_dict() for e in pooled_poms.log])


def test_a_dask_cluster_evaluates_a_registered_environment(drifter):
    from distributed import Client, LocalCluster

    P = init_uniform(drifter.policy, 12, make_rng(3, "own"))
    serial = evaluate("own-drifter", P)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        remote = evaluate("own-drifter", P, executor=client)
    assert all(a.same_as(b) for a, b in zip(serial.items, remote.items))


@pytest.mark.parametrize("args, message", [
    (("bad name!", "own_env:Drifter"), "name must be a non-empty string of letters, digits"),
    (("own-x", "own_env.Drifter"), "factory must be 'package.module:Class'; got 'own_env.Drifter'"),
    (("own-x", "no_such_module:Env"), "factory 'no_such_module:Env': cannot import 'no_such_module'"),
    (("own-x", "own_env:Missing"), "factory 'own_env:Missing': module 'own_env' has no 'Missing'"),
    (("own-x", "own_env:NoDescriptor"), "NoDescriptor lacks max_steps (a positive integer), act_steps (a positive "
                                        "integer), descriptor (GridDescriptor), step(), joint_speeds(), trace(), "
                                        "behaviour() of thesislib.envs.protocol.QDEnvironment"),
    (("kicker", "own_env:Drifter"), "environment 'kicker' is already registered (thesislib.envs.bipeds:KickerEnv); "
                                    "pass replace=True"),
])
def test_malformed_registrations_are_clear_errors(args, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)").replace(".", r"\.")):
        register_env(*args)
    assert "own-x" not in ENVIRONMENTS


def test_dt_must_be_positive_and_builtins_stay():
    with pytest.raises(ValueError, match="dt \\(seconds per step\\) must be a positive number"):
        register_env("own-x", "own_env:Drifter", dt=0.0)
    with pytest.raises(ValueError, match="cannot be unregistered"):
        unregister_env("walker")


def test_builtin_sizes_agree_with_their_classes():
    from thesislib.envs.registry import class_of

    for info in ENVIRONMENTS.values():
        if info.name == "panda":
            continue  # importing pybullet here costs seconds; test_part2_envs checks its sizes
        cls = class_of(info)
        assert (cls.obs_dim, cls.act_dim) == (info.obs_dim, info.act_dim), info.name


@pytest.mark.long
def test_the_readme_example_runs(tmp_path, repo):
    import re
    import subprocess
    import sys

    readme = (repo / "README.md").read_text(encoding="utf-8")
    block = re.search(r"```python\n(from thesislib\.envs\.registry import register_env\n.*?)```", readme, re.S)
    assert block, "the README's own-environment example is missing"
    assert len(block.group(1).strip().splitlines()) < 30
    script = tmp_path / "example.py"
    script.write_text(block.group(1), encoding="utf-8")
    proc = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert re.fullmatch(r"MAP-Elites \d+\.\d%, PoMS \d+\.\d% of the cells\n", proc.stdout), proc.stdout
