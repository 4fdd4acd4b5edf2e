"""Long runs survive faults: a lost worker, an interrupt, a checkpoint that cannot be written or read.

Every fault is driven from inside the test, never by a timer: a worker dies on a
marker file (:mod:`faults`, installed in the test's worker processes only), a signal is raised
at a chosen evaluation, a write fails on the call the test picks.
"""

from __future__ import annotations

import errno
import json
import signal

import cloudpickle
import faults
import numpy as np
import pytest
from faults import MARKER_VARIABLE, FaultPlugin, FaultyPool, plain_pool

cloudpickle.register_pickle_by_value(faults)  # Dask workers need not find the tests folder

from thesislib import cli
from thesislib.envs.registry import env_info
from thesislib.evaluation import evaluate
from thesislib.evaluation.pool import WorkerLost
from thesislib.manifold import TrainConfig
from thesislib.policies import init_uniform
from thesislib.qd import MapElites, RunConfig, checkpoints, make_run, run_loops
from thesislib.qd.core import loop as qd_loop
from thesislib.qd.io.checkpoints import CheckpointError, resume
from thesislib.seeding import make_rng

pytestmark = pytest.mark.long  # minutes in all: left out of `make test-fast`

TINY = dict(env="striker2d", latent=4, hidden=16, sigma=0.1, n_init=24, batch_size=8, iterations_per_loop=2,
            train=TrainConfig(lr=1e-3, max_epochs=5, min_epochs=2, window=2))
CLI_RUN = ["--env", "striker2d", "--scale", "smoke", "--seed", "1"]


def _same_archive(a, b) -> None:
    ea, eb = a.elites(), b.elites()
    for key in ea:
        np.testing.assert_array_equal(ea[key], eb[key], err_msg=key)


@pytest.fixture
def kill_marker(tmp_path, monkeypatch):
    """``arm(n)``: the next ``n`` chunks started by worker processes kill their worker (one each)."""
    prefix = tmp_path / "kill-worker"
    monkeypatch.setenv(MARKER_VARIABLE, str(prefix))

    def arm(n: int = 1) -> None:
        for k in range(n):
            (tmp_path / f"kill-worker.{k}").write_text("")

    def left() -> int:
        return len([p for p in tmp_path.glob("kill-worker.*") if p.suffix[1:].isdigit()])

    def crash_on(value: float) -> None:  # every worker that gets this policy dies
        (tmp_path / "kill-worker.policy").write_text(repr(value))

    def disarm() -> None:
        for p in tmp_path.glob("kill-worker.*"):
            p.unlink()

    arm.left, arm.crash_on, arm.disarm = left, crash_on, disarm
    return arm


# -- a lost worker ------------------------------------------------------------------------------
def test_a_batch_survives_a_killed_pool_worker(kill_marker):
    P = init_uniform(env_info("striker2d").policy, 24, make_rng(0, "faults"))
    undisturbed = evaluate("striker2d", P)
    with FaultyPool(2) as pool:
        kill_marker(1)
        batch = evaluate("striker2d", P, executor=pool)
        assert kill_marker.left() == 0  # the marker was used: a worker really died
        assert batch.restarts == 1 and pool.restarts == 1
        assert all(a.same_as(b) for a, b in zip(undisturbed.items, batch.items))


def test_a_pool_that_keeps_losing_workers_gives_up_with_one_line(kill_marker):
    P = init_uniform(env_info("striker2d").policy, 16, make_rng(1, "faults"))
    with FaultyPool(2, max_restarts=2) as pool:
        kill_marker(40)  # every chunk, every policy: something other than one policy is wrong
        with pytest.raises(WorkerLost, match=r"3 policies killed their process-pool worker twice each in one "
                                             r"batch on striker2d \(max_restarts=2\)") as info:
            evaluate("striker2d", P, executor=pool)
        assert "\n" not in str(info.value)
        kill_marker.disarm()
        assert evaluate("striker2d", P, executor=pool).n_failed == 0  # the next batch restarts the pool and works


def test_a_policy_that_always_kills_its_worker_becomes_a_failed_evaluation(kill_marker):
    P = init_uniform(env_info("striker2d").policy, 12, make_rng(4, "faults"))
    undisturbed = evaluate("striker2d", P)
    kill_marker.crash_on(float(P[5, 0]))
    with FaultyPool(2) as pool:
        batch = evaluate("striker2d", P, executor=pool)
    assert batch.ok.tolist() == [i != 5 for i in range(12)]
    assert batch[5].reason == "worker process died evaluating this policy (twice)" and batch.cells[5] == -1
    assert all(a.same_as(b) for i, (a, b) in enumerate(zip(undisturbed.items, batch.items)) if i != 5)
    assert batch.restarts == 4  # two for the chunk, two for the policy on its own


def test_a_plain_process_pool_says_what_to_use_instead(kill_marker):
    P = init_uniform(env_info("striker2d").policy, 8, make_rng(2, "faults"))
    with plain_pool(2) as pool:
        kill_marker(1)
        with pytest.raises(WorkerLost, match="use thesislib.evaluation.pool.WorkerPool"):
            evaluate("striker2d", P, executor=pool)


def test_a_poms_run_with_a_killed_worker_equals_an_undisturbed_run(kill_marker):
    cfg = RunConfig(**TINY, seed=4)
    undisturbed = make_run(cfg).run_loops(1)
    with FaultyPool(2) as pool:
        kill_marker(2)  # two deaths: in two batches (two restarts), or at once in one (one restart)
        disturbed = make_run(cfg, pool).run_loops(1)
        assert kill_marker.left() == 0 and 1 <= pool.restarts <= 2
    _same_archive(undisturbed.archive, disturbed.archive)
    assert json.dumps([e.to_dict() for e in undisturbed.log]) == json.dumps([e.to_dict() for e in disturbed.log])


def test_a_dask_cluster_reschedules_a_killed_worker(kill_marker):
    from distributed import Client, LocalCluster

    P = init_uniform(env_info("striker2d").policy, 24, make_rng(3, "faults"))
    undisturbed = evaluate("striker2d", P)
    cfg = RunConfig(**TINY, seed=7)
    undisturbed_run = make_run(cfg).run_loops(1)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        client.register_plugin(FaultPlugin())  # the workers (and their replacements) obey the markers
        kill_marker(1)
        batch = evaluate("striker2d", P, executor=client, chunksize=3)
        assert kill_marker.left() == 0
        kill_marker(1)
        disturbed_run = make_run(cfg, client).run_loops(1)
        assert kill_marker.left() == 0
    assert all(a.same_as(b) for a, b in zip(undisturbed.items, batch.items))
    _same_archive(undisturbed_run.archive, disturbed_run.archive)


# -- interrupts -----------------------------------------------------------------------------------
@pytest.fixture
def default_signals():
    """SIGINT and SIGTERM with Python's default handlers, whatever this test process inherited (a
    background job of a non-interactive shell starts with SIGINT ignored); restored afterwards."""
    before = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    yield
    for sig, handler in before.items():
        signal.signal(sig, handler)


def test_an_ignored_sigint_stays_ignored(tmp_path, monkeypatch):
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        _interrupt_at(monkeypatch, signal.SIGINT, call=4)
        assert cli.main(["run", *CLI_RUN, "--out", str(tmp_path / "r")]) == 0  # ran to the end
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, before)


def _interrupt_at(monkeypatch, signum: int, call: int) -> None:
    """Deliver ``signum`` to this process during the ``call``-th batch evaluation of a run."""
    real = qd_loop.evaluate
    count = {"n": 0}

    def evaluate_then_signal(*args, **kwargs):
        count["n"] += 1
        if count["n"] == call:
            signal.raise_signal(signum)
        return real(*args, **kwargs)

    monkeypatch.setattr(qd_loop, "evaluate", evaluate_then_signal)


@pytest.mark.parametrize("signum, workers", [(signal.SIGINT, 1), (signal.SIGTERM, 1), (signal.SIGTERM, 2)])
def test_an_interrupted_cli_run_resumes_to_the_uninterrupted_result(tmp_path, monkeypatch, capsys, signum, workers,
                                                                   default_signals):
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    assert cli.main(["run", *CLI_RUN, "--out", str(whole)]) == 0
    # smoke: 1 initial batch, then 2 loops x 2 iterations; batch 4 is inside loop 2
    _interrupt_at(monkeypatch, signum, call=4)
    assert cli.main(["run", *CLI_RUN, "--workers", str(workers), "--out", str(cut)]) == 128 + signum
    err = capsys.readouterr().err
    assert f"stopped by {signal.Signals(signum).name}; the checkpoint in {cut} holds loop 1 of 2" in err
    assert f"python -m thesislib run --out {cut} --resume" in err
    assert sorted(p.name for p in cut.iterdir()) == ["loop-0001.npz", "loop-0001.pt", "state.json"]
    monkeypatch.undo()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handlers restored
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
    assert cli.main(["run", "--out", str(cut), "--resume", "--workers", str(workers)]) == 0
    a, b = resume(whole), resume(cut)
    _same_archive(a.archive, b.archive)
    assert [e.size for e in a.log] == [e.size for e in b.log]


def test_an_interrupted_chapter4_call_records_the_collections_it_finished(tmp_path, monkeypatch, capsys,
                                                                          default_signals):
    """A signal in the second collection: the call's provenance counts the first as done; the next call
    finishes the rest."""
    args = ["chapter4", "--scale", "smoke", "--study", "large", "--out", str(tmp_path), "--run",
            "--stage", "collections"]
    _interrupt_at(monkeypatch, signal.SIGTERM, call=8)  # smoke: 5 evaluations per collection
    assert cli.main(args) == 128 + signal.SIGTERM
    assert "stopped by SIGTERM during" in capsys.readouterr().err
    calls = json.loads((tmp_path / "provenance.json").read_text())["calls"]
    assert [(c["runs_done"], c["runs_failed"]) for c in calls] == [(1, 0)]
    monkeypatch.undo()
    assert cli.main(args) == 0
    calls = json.loads((tmp_path / "provenance.json").read_text())["calls"]
    assert [c["runs_done"] for c in calls] == [1, 4]  # the second call: all four finished (one already was)


@pytest.mark.slow
def test_a_killed_call_stays_on_record_until_its_last_heartbeat(tmp_path):
    """SIGKILL gives a call no chance to write its end: its record, written when it started and renewed
    by the heartbeat, still says when it ran (state "running", ending at its last renewal), and counts in
    the wall time. A 41,000-evaluation collection, killed after a few heartbeats."""
    import os
    import subprocess
    import sys
    import time

    from thesislib.paths import REPO_ROOT
    from thesislib.qd.io.provenance import wall_seconds

    env = {**os.environ, "THESISLIB_HEARTBEAT": "0.5", "PYTHONPATH": str(REPO_ROOT)}
    cmd = [sys.executable, "-m", "thesislib", "chapter4", "--scale", "book", "--study", "large", "--collection",
           "fitness/0", "--out", str(tmp_path), "--run", "--stage", "collections", "--workers", "1"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=tmp_path)
    prov, calls, deadline = tmp_path / "provenance.json", [], time.monotonic() + 120
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            calls = json.loads(prov.read_text())["calls"] if prov.exists() else []
            if calls and calls[0]["wall_seconds"] >= 2.0:
                break
            time.sleep(0.2)
        assert proc.poll() is None, proc.stderr.read().decode()
        proc.kill()
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    (call,) = json.loads(prov.read_text())["calls"]
    assert call["state"] == "running" and call["id"] and call["runs_done"] == 0
    assert call["wall_seconds"] >= 2.0 and wall_seconds([call]) >= 2.0  # whole seconds, as recorded
    assert call["command"].endswith("--run --stage collections --workers 1")


def test_a_call_is_on_record_from_its_start_and_says_how_it_ended(tmp_path, monkeypatch, default_signals):
    """Finished: state "done"; stopped by a signal: "interrupted"; each under its own id, once."""
    args = ["chapter4", "--scale", "smoke", "--study", "large", "--out", str(tmp_path), "--run",
            "--stage", "collections"]
    _interrupt_at(monkeypatch, signal.SIGTERM, call=8)
    assert cli.main(args) == 128 + signal.SIGTERM
    monkeypatch.undo()
    assert cli.main(args) == 0
    calls = json.loads((tmp_path / "provenance.json").read_text())["calls"]
    assert [c["state"] for c in calls] == ["interrupted", "done"] and len({c["id"] for c in calls}) == 2


def test_a_bad_heartbeat_interval_is_named_before_anything_runs(tmp_path, monkeypatch, capsys):
    for bad in ("0", "-1", "soon", "nan", "inf"):
        monkeypatch.setenv("THESISLIB_HEARTBEAT", bad)
        for command in (["chapter4", "--scale", "smoke", "--study", "large"], ["chapter5", "--scale", "smoke"]):
            assert cli.main([*command, "--out", str(tmp_path / "r"), "--run"]) == 2
            err = capsys.readouterr().err.strip().splitlines()
            assert err == [f"thesislib: THESISLIB_HEARTBEAT must be a positive number of seconds; got {bad!r}"]
    assert not (tmp_path / "r").exists()


def test_merged_provenances_keep_each_call_once_in_its_latest_record():
    """A runs folder merged while one of its calls ran, and again after: the call is kept once, as its
    later record says; calls recorded only at their end (no id) are kept where they are equal."""
    from thesislib.qd.io.provenance import union_of_calls

    old_style = {"command": "c", "started": "2026-12-17T10:00:00+00:00", "finished": "2026-12-17T11:00:00+00:00"}
    running = {"id": "a", "state": "running", "command": "c", "started": "2026-12-17T12:00:00+00:00",
               "finished": "2026-12-17T12:30:00+00:00"}
    later = {**running, "state": "done", "finished": "2026-12-17T13:00:00+00:00"}
    other = {**running, "id": "b", "started": "2026-12-17T09:00:00+00:00"}
    assert union_of_calls([old_style, running], [later, old_style, other]) == [other, old_style, later]
    assert union_of_calls([later], [running]) == [later]


def test_a_call_of_an_unknown_state_is_refused(tmp_path):
    import datetime as dt

    from thesislib.qd.io.provenance import PrecomputedError, check_provenance, record_call

    path = record_call(tmp_path, ["chapter5", "--run"], dt.datetime.now(dt.timezone.utc), 1.0, 1, 0)
    prov = json.loads(path.read_text())
    assert prov["calls"][0]["state"] == "done"
    check_provenance(prov, "p")
    prov["calls"][0]["state"] = "lost"
    with pytest.raises(PrecomputedError, match="call 0 of the provenance has state 'lost'; allowed: running, done"):
        check_provenance(prov, "p")


def test_an_interrupted_run_on_a_dask_cluster_resumes_to_the_uninterrupted_result(tmp_path, monkeypatch, capsys,
                                                                                   default_signals):
    from distributed import LocalCluster

    whole, cut = tmp_path / "whole", tmp_path / "cut"
    assert cli.main(["run", *CLI_RUN, "--out", str(whole)]) == 0
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        dask = ["--scheduler", cluster.scheduler_address]
        _interrupt_at(monkeypatch, signal.SIGINT, call=4)
        assert cli.main(["run", *CLI_RUN, *dask, "--out", str(cut)]) == 130
        assert f"the checkpoint in {cut} holds loop 1 of 2" in capsys.readouterr().err
        monkeypatch.undo()
        assert cli.main(["run", "--out", str(cut), "--resume", *dask]) == 0
    _same_archive(resume(whole).archive, resume(cut).archive)


def test_a_signal_during_a_checkpoint_write_waits_for_it(tmp_path, monkeypatch, default_signals):
    run = run_loops(make_run(RunConfig(**TINY, seed=5)), 1, tmp_path)
    real = checkpoints.atomic_write_text

    def write_with_signal(path, text):
        signal.raise_signal(signal.SIGINT)  # arrives after the archive and weights, before state.json
        real(path, text)

    monkeypatch.setattr(checkpoints, "atomic_write_text", write_with_signal)
    run.loop += 1
    with pytest.raises(KeyboardInterrupt):
        checkpoints.save(run, tmp_path)
    assert json.loads((tmp_path / "state.json").read_text())["tag"] == "loop-0002"  # written whole first
    assert sorted(p.name for p in tmp_path.iterdir()) == ["loop-0002.npz", "loop-0002.pt", "state.json"]


# -- checkpoint writes that fail ------------------------------------------------------------------
@pytest.mark.parametrize("failing", ["archive", "weights", "state", "weights-full"])
def test_a_checkpoint_that_cannot_be_written_keeps_the_previous_one(tmp_path, monkeypatch, capsys, failing):
    """The folder turns read-only (or the disk fills up) after the first checkpoint. The suite may
    run as root, for whom chmod does not block writes, so the failure is raised where the file would
    be written, with the errno a read-only folder gives."""
    out = tmp_path / "run"
    first = run_loops(make_run(RunConfig(**TINY, seed=6)), 0, out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def refuse(*args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied", str(out))

    def torch_full(*args, **kwargs):  # how torch.save reports a full disk: a RuntimeError, not an OSError
        raise RuntimeError("[enforce fail at inline_container.cc:595] . unexpected pos 64 vs 0")

    target = {"archive": (qd_loop.GridArchive, "save", refuse), "weights": (qd_loop.torch, "save", refuse),
              "state": (checkpoints, "atomic_write_text", refuse),
              "weights-full": (qd_loop.torch, "save", torch_full)}[failing]
    monkeypatch.setattr(*target)
    with pytest.raises(CheckpointError) as info:
        run_loops(first, 1, out)
    message = str(info.value)
    reason = "RuntimeError: [enforce fail" if failing == "weights-full" else "Permission denied"
    assert f"could not write the checkpoint of loop 1 into {out}: {reason}" in message
    assert "the checkpoint of loop 0 there is intact" in message and "\n" not in message
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # nothing half-written is left
    monkeypatch.undo()
    assert resume(out).loop == 0


def test_the_cli_reports_a_failed_checkpoint_write_in_one_line(tmp_path, monkeypatch, capsys):
    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(checkpoints, "atomic_write_text", full)
    assert cli.main(["run", *CLI_RUN, "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("thesislib: could not write the checkpoint of loop 0 into ")
    assert err[-1].endswith("No space left on device; there is no earlier checkpoint there")


# -- damaged checkpoints --------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["state.json", "loop-0001.npz", "loop-0001.pt"])
def test_a_truncated_checkpoint_file_is_a_one_line_error_naming_it(tmp_path, capsys, name):
    out = tmp_path / "run"
    assert cli.main(["run", *CLI_RUN, "--loops", "1", "--out", str(out)]) == 0
    path = out / name
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    capsys.readouterr()
    assert cli.main(["run", "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"thesislib: {path} is damaged or truncated (")


def test_a_state_json_without_a_field_is_a_one_line_error_naming_it(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli.main(["run", *CLI_RUN, "--loops", "1", "--out", str(out)]) == 0
    state = json.loads((out / "state.json").read_text())
    del state["rng"]
    (out / "state.json").write_text(json.dumps(state))
    capsys.readouterr()
    assert cli.main(["run", "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"thesislib: {out / 'state.json'} is damaged or truncated (KeyError: 'rng'); delete the run's "
                   f"folder to start it again, or restore the file"]


def test_a_missing_archive_is_named(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli.main(["run", *CLI_RUN, "--loops", "1", "--out", str(out)]) == 0
    (out / "loop-0001.npz").unlink()
    assert cli.main(["run", "--out", str(out), "--resume"]) == 2
    assert f"{out / 'loop-0001.npz'} is missing" in capsys.readouterr().err


# -- an unreachable scheduler ---------------------------------------------------------------------
def test_an_unreachable_scheduler_is_a_one_line_error_within_the_timeout(tmp_path, capsys):
    import socket
    import time

    import distributed  # noqa: F401  (imported before the clock starts)

    with socket.socket() as s:  # a port that nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t = time.perf_counter()
    rc = cli.main(["run", *CLI_RUN, "--scheduler", f"tcp://127.0.0.1:{port}", "--connect-timeout", "2",
                   "--out", str(tmp_path / "r")])
    elapsed = time.perf_counter() - t
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1
    assert err[0].startswith(f"thesislib: no Dask scheduler answered at tcp://127.0.0.1:{port} within 2 s")
    assert elapsed < 2 + 5  # the connect timeout, plus Dask's own start-up


# -- chapter5 --run ---------------------------------------------------------------------------------
def test_chapter5_goes_on_past_a_failed_run_and_a_second_call_retries_it(tmp_path, monkeypatch, capsys):
    from thesislib.qd.studies import chapter5

    budget = chapter5.search_budget("smoke")
    jobs = [(chapter5.run_config("striker2d", m, 0, budget), budget.loops)
            for m in ("mape-iso", "ps-uniform", "mape-isolinedd")]
    monkeypatch.setattr(cli, "chapter5_jobs", lambda plan: jobs)
    real = MapElites.run_loop
    state = {"broken": True}

    def run_loop(self):
        if self.config.method == "ps-uniform" and state["broken"]:
            raise RuntimeError("simulated: this run's node ran out of memory")
        return real(self)

    monkeypatch.setattr(MapElites, "run_loop", run_loop)
    args = ["chapter5", "--scale", "smoke", "--out", str(tmp_path), "--run"]
    assert cli.main(args) == 1
    captured = capsys.readouterr()
    assert "1 of 3 runs failed (the others are done)" in captured.err
    assert "ps-uniform" in captured.err and "simulated: this run's node ran out of memory" in captured.err
    assert captured.out.count("evaluations") == 2
    state["broken"] = False
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    assert out.count("evaluations") == 3
    for config, loops in jobs:
        from thesislib.qd.io.runs import run_name

        assert resume(tmp_path / run_name(config)).loop == loops
