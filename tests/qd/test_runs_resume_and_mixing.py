import json

import numpy as np
import pytest

from thesislib.manifold import TrainConfig
from thesislib.qd import MapElites, RunConfig, make_run, run_loops
from thesislib.qd.core.mixing import MIXING_CLASSES, make_mixing
from thesislib.qd.io.checkpoints import CheckpointError, resume

TINY = dict(env="striker2d", n_init=24, batch_size=8, iterations_per_loop=2,
            train=TrainConfig(lr=1e-3, max_epochs=5, min_epochs=2, window=2))
MODEL = dict(latent=4, hidden=16)  # the methods with a manifold model


def _same(a: MapElites, b: MapElites):
    ea, eb = a.archive.elites(), b.archive.elites()
    for k in ea:
        np.testing.assert_array_equal(ea[k], eb[k])
    assert json.dumps([e.to_dict() for e in a.log]) == json.dumps([e.to_dict() for e in b.log])
    if a.retraining is not None:
        np.testing.assert_array_equal(a.retraining.errors, b.retraining.errors)
    assert a.emitter.state_dict() == b.emitter.state_dict()


@pytest.mark.parametrize("method", ["poms", "poms-pinv", "poms-pca", "poms-no-jacobian"])
def test_a_killed_and_resumed_run_equals_an_uninterrupted_one(tmp_path, method):
    cfg = RunConfig(**TINY, **MODEL, method=method, seed=3)
    whole = make_run(cfg).run_loops(2)
    first = run_loops(make_run(cfg), 1, tmp_path)  # "killed" after loop 1
    resumed = run_loops(resume(tmp_path, expect=cfg), 2, tmp_path)
    assert resumed.loop == whole.loop == 2 and first.loop == 1
    _same(whole, resumed)
    assert sorted(p.name for p in tmp_path.iterdir())[-1] == "state.json"
    assert not any("loop-0001" in p.name for p in tmp_path.iterdir())


@pytest.mark.parametrize("bookkeeping", ["book", "authors"])
def test_a_run_killed_in_the_middle_of_a_fit_resumes_it_to_the_same_run(tmp_path, monkeypatch, bookkeeping):
    """Issue 41: a fit saves its state into the run's folder as it goes (here after every epoch); a run
    killed in loop 2's fit resumes from loop 1's checkpoint, makes loop 2's children again, finds its fit's
    state and goes on with it: the run an uninterrupted one is, and the fit's file is gone at the end."""
    from thesislib.manifold import FitCheckpoint
    from thesislib.qd.io import checkpoints

    train = TrainConfig(lr=1e-3, max_epochs=12, min_epochs=10, window=3)
    cfg = RunConfig(**{**TINY, "train": train}, **MODEL, method="poms", seed=4, bookkeeping=bookkeeping)
    whole = make_run(cfg).run_loops(2)
    monkeypatch.setattr(checkpoints, "FIT_SAVE_SECONDS", 0.0)
    original, saved = FitCheckpoint.save, []

    def save(self, state):  # the fits of loops 0 and 1 save 12 states each; stop in loop 2's, after its 5th
        original(self, state)
        saved.append(state["epoch"])
        if len(saved) == 12 + 12 + 5:
            raise KeyboardInterrupt

    monkeypatch.setattr(FitCheckpoint, "save", save)
    with pytest.raises(KeyboardInterrupt):
        run_loops(make_run(cfg), 2, tmp_path)
    assert (tmp_path / "fit.pt").exists() and resume(tmp_path).loop == 1
    resumed_from = len(saved)
    resumed = run_loops(resume(tmp_path, expect=cfg), 2, tmp_path)
    assert saved[resumed_from] == 6  # loop 2's fit went on from its 5th epoch
    _same(whole, resumed)
    for a, b in zip(whole.retraining.model.state_dict().values(), resumed.retraining.model.state_dict().values()):
        assert a.equal(b)
    assert whole.retraining.history == resumed.retraining.history
    assert not (tmp_path / "fit.pt").exists()


def test_a_run_chooses_its_engine_and_may_resume_on_another(tmp_path):
    """RunConfig.engine (issue 42): the engines give the same bits, so a run checkpointed on one resumes
    on another to the archive of an uninterrupted run; the checkpoint records the engine last used."""
    with pytest.raises(ValueError, match="engine must be one of compiled, lean, gymnasium; got 'box2d'"):
        RunConfig(**TINY, **MODEL, engine="box2d")
    cfg = RunConfig(**TINY, **MODEL, method="poms", seed=5)
    whole = make_run(cfg).run_loops(2)
    lean = RunConfig(**TINY, **MODEL, method="poms", seed=5, engine="lean")
    first = run_loops(make_run(lean), 1, tmp_path)
    assert first.engine == "lean" and json.loads((tmp_path / "state.json").read_text())["config"]["engine"] == "lean"
    resumed = run_loops(resume(tmp_path, expect=cfg, engine="compiled"), 2, tmp_path)
    assert resumed.engine == "compiled" and resumed.config == cfg
    _same(whole, resumed)
    assert json.loads((tmp_path / "state.json").read_text())["config"]["engine"] == "compiled"
    state = json.loads((tmp_path / "state.json").read_text())  # a checkpoint written before the field
    del state["config"]["engine"]
    (tmp_path / "state.json").write_text(json.dumps(state))
    assert resume(tmp_path).config.engine == "compiled"


def test_logs_record_the_mixing_ratio():
    run = make_run(RunConfig(**TINY, **MODEL, mixing="fixed", seed=1)).run_loops(1)
    ratios = [e.mixing_ratio for e in run.log[1:]]
    assert len(ratios) == 2 and all(0.0 <= r <= 1.0 for r in ratios)
    assert run.evaluations == 24 + 2 * 8


def test_resume_errors(tmp_path):
    with pytest.raises(CheckpointError, match="no checkpoint to resume"):
        resume(tmp_path)
    cfg = RunConfig(**TINY, seed=0)
    run_loops(make_run(cfg), 0, tmp_path)
    other = RunConfig(**{**TINY, "env": "kicker"})
    with pytest.raises(CheckpointError, match="is a poms run on striker2d, not poms on kicker"):
        resume(tmp_path, expect=other)
    state = json.loads((tmp_path / "state.json").read_text())
    state["version"] = 99
    (tmp_path / "state.json").write_text(json.dumps(state))
    with pytest.raises(CheckpointError, match="version 99"):
        resume(tmp_path)


def test_mixing_strategies():
    rng = np.random.default_rng(0)
    errors = np.array([0.1, 2.0, 0.5, 3.0])  # squared reconstruction errors; the threshold is their loop mean
    assert make_mixing("region").decide(errors, 1.0, rng).tolist() == [True, False, True, False]
    # Algorithm 6 as the authors' code runs it: at least one child of each kind
    assert make_mixing("region").decide(errors, 10.0, rng).tolist() == [False, True, True, True]
    assert make_mixing("region").decide(errors, 0.01, rng).tolist() == [False, False, False, True]
    assert make_mixing("none").decide(errors, 1.0, rng).all()
    # Algorithm 3: exactly half and half, the first half in parameter space
    assert make_mixing("fixed").decide(np.zeros(5), 1.0, rng).tolist() == [False, False, True, True, True]
    imp = make_mixing("improvement")
    imp.update(np.array([True, True]), np.array([0, 0]))
    assert not imp.decide(errors, 1.0, rng).any()
    imp.update(np.array([False, False]), np.array([1, 0]))  # a parameter-space child found a new cell
    assert imp.decide(errors, 1.0, rng).all()
    imp.update(np.array([True, True]), np.array([2, 2]))  # replacements only: no new behaviour
    assert not imp.decide(errors, 1.0, rng).any()
    # Algorithm 4: two arms, the whole batch latent (arm 0) or in parameter space (arm 1), rewarded by
    # the share of new behaviours
    ucb = make_mixing("ucb")
    assert ucb.bandit.n_arms == 2
    first = ucb.decide(errors, 1.0, rng)
    assert first.all() and ucb.arm == 0
    ucb.update(first, np.array([1, 2, 0, 0]))  # one new cell in four, one replacement
    assert ucb.bandit.values.tolist() == [0.125, 0.0] and ucb.bandit.counts.sum() == 3
    second = ucb.decide(errors, 1.0, rng)
    assert not second.any() and ucb.arm == 1  # the unexplored arm's bonus wins
    with pytest.raises(ValueError, match="allowed: none, fixed, ucb, improvement, region"):
        make_mixing("greedy")
    for name, cls in MIXING_CLASSES.items():  # a state survives a round trip; a checkpoint of before issue 42
        mixing, other = cls(), cls()          # (every strategy's fields in every state) still loads
        mixing.update(np.array([True]), np.array([1]))
        other.load_state_dict(mixing.state_dict())
        assert other.state_dict() == mixing.state_dict()
        old = {"name": name, "bandit": make_mixing("ucb").bandit.state_dict(), "arm": None, "filled_new_cell": None}
        cls().load_state_dict(old)
    with pytest.raises(ValueError, match="mixing state is for 'ucb', not 'region'"):
        make_mixing("region").load_state_dict({"name": "ucb"})
    with pytest.raises(ValueError, match="scaling of poms must be one of transpose, pinv, pinv-matched; got 'exact'"):
        RunConfig(scaling="exact")
    with pytest.raises(ValueError, match="scaling of poms-no-jacobian must be one of none"):
        RunConfig(method="poms-no-jacobian", scaling="pinv")
    with pytest.raises(ValueError, match="unknown environment"):
        RunConfig(env="hopper")


def test_command_line_runs_resumes_and_refuses_clearly(tmp_path, capsys):
    from thesislib.cli import main

    out = tmp_path / "run"
    args = ["run", "--env", "striker2d", "--scale", "smoke", "--loops", "1", "--latent", "4", "--out", str(out)]
    assert main(args) == 0
    assert main(args) == 2 and "use --resume" in capsys.readouterr().err
    assert main(["run", "--out", str(out), "--resume", "--loops", "2"]) == 0
    state = json.loads((out / "state.json").read_text())
    assert state["loop"] == 2 and state["method"] == "poms"
    assert main(["run", "--out", str(tmp_path / "empty"), "--resume"]) == 2
    assert "no checkpoint to resume" in capsys.readouterr().err
    assert main(["run", "--env", "striker2d", "--scale", "huge", "--out", str(tmp_path / "x")]) == 2


@pytest.mark.parametrize("method", ["mape-iso", "mape-isolinedd", "dde", "ps-uniform", "ps-glorot"])
def test_baselines_run_and_resume_exactly(tmp_path, method):
    cfg = RunConfig(**TINY, **(MODEL if method == "dde" else {}), method=method, seed=2)
    whole = make_run(cfg).run_loops(2)
    run_loops(make_run(cfg), 1, tmp_path)
    resumed = resume(tmp_path, expect=cfg).run_loops(2)
    _same(whole, resumed)
    assert whole.config.method == method and whole.evaluations == 24 + 2 * 2 * 8
    if method == "dde":
        assert whole.emitter.bandit.counts.sum() == 9 + 4  # one update per iteration, chosen arm only
    with pytest.raises(ValueError, match="method .cma-me. does not exist; allowed: poms, poms-pinv, poms-pca"):
        RunConfig(**TINY, method="cma-me")


def test_configuration_fields_are_checked_against_the_method():
    with pytest.raises(ValueError, match="method mape-iso has no manifold model, so latent must be left unset"):
        RunConfig(method="mape-iso", latent=8)
    with pytest.raises(ValueError, match="method ps-uniform has no mutation size, so sigma must be left unset"):
        RunConfig(method="ps-uniform", sigma=0.1)
    with pytest.raises(ValueError, match="does not mutate in a latent space, so mixing must be left unset"):
        RunConfig(method="dde", mixing="ucb")
    with pytest.raises(ValueError, match="n_init must be a positive integer; got 0"):
        RunConfig(n_init=0)
    with pytest.raises(ValueError, match="add_condition must be one of fitness"):
        RunConfig(add_condition="best")
    with pytest.raises(ValueError, match="unknown configuration fields operator"):
        RunConfig.from_dict({**RunConfig().to_dict(), "operator": "poms"})
    c = RunConfig(env="kicker")  # the defaults are filled in from the method and Table 5.1
    assert (c.latent, c.sigma, c.scaling, c.mixing) == (100, 0.01, "transpose", "region")
    assert RunConfig(env="kicker", method="mape-iso").sigma == 0.1
    assert RunConfig.from_dict(c.to_dict()) == c


@pytest.mark.long  # seconds: out of make test-fast
def test_serial_pool_and_dask_give_the_same_archive():
    import concurrent.futures as cf

    from distributed import Client, LocalCluster

    cfg = RunConfig(**TINY, **MODEL, seed=5)
    serial = make_run(cfg).run_loops(1)
    with cf.ProcessPoolExecutor(2) as pool:
        pooled = make_run(cfg, executor=pool).run_loops(1)
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster, Client(cluster) as c:
        dasked = make_run(cfg, executor=c).run_loops(1)
    _same(serial, pooled)
    _same(serial, dasked)
    assert serial.timing["rollouts"] > 0 and serial.timing["other"] > 0


def test_statistics_helpers():
    from thesislib.qd.studies.stats import curve, mann_whitney, quartiles

    logs = [[{"evaluations": 10, "coverage": 0.1}, {"evaluations": 30, "coverage": 0.3}],
            [{"evaluations": 20, "coverage": 0.2}]]
    grid, values = curve(logs)
    assert grid.tolist() == [10, 20, 30]
    np.testing.assert_allclose(values, [[0.1, 0.1, 0.3], [np.nan, 0.2, 0.2]])
    med, lo, hi = quartiles(values)
    assert med[1] == pytest.approx(0.15)
    assert mann_whitney([1, 2, 3, 4], [10, 11, 12, 13]) < 0.05
    assert np.isnan(mann_whitney([1], [2, 3]))


def test_a_run_sets_its_own_torch_thread_count_and_restores_it():
    import torch

    cfg = RunConfig(**TINY, **MODEL, seed=4)
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        a = make_run(cfg).run_loops(1)
        assert torch.get_num_threads() == 2
        torch.set_num_threads(1)
        b = make_run(cfg).run_loops(1)
    finally:
        torch.set_num_threads(before)
    _same(a, b)
    with pytest.raises(ValueError, match="torch_threads must be a positive integer"):
        RunConfig(**TINY, torch_threads=0)


def test_calls_into_one_folder_share_its_runs(tmp_path):
    """Two calls into one runs folder (one core each): a run another call is making is skipped, not
    started twice; once its claim ends, the next call makes it (issue 39's row (b), whose training
    runs on one core)."""
    from thesislib.qd.io.runs import run_name
    from thesislib.qd.studies.batch import Batch

    jobs = [(RunConfig(**TINY, method="mape-iso", seed=s), 1) for s in (0, 1)]
    holder = Batch(jobs, tmp_path, "smoke")
    claim = holder._claim(run_name(jobs[0][0]))  # the other call, making seed 0
    batch = Batch(jobs, tmp_path, "smoke", progress=False).run()
    assert batch.skipped == [run_name(jobs[0][0])] and batch.done == 1 and batch.failed == []
    assert not (tmp_path / run_name(jobs[0][0]) / "state.json").exists()
    claim.close()
    again = Batch(jobs, tmp_path, "smoke", progress=False).run()
    assert again.skipped == [] and again.done == 2
    assert (tmp_path / run_name(jobs[0][0]) / "state.json").exists()
