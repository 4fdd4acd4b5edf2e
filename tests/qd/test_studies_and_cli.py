"""Run summaries read back from CLI folders, the chapter-5 job list, and chapter 5's notebook plotting a runs folder."""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
from pathlib import Path

import jupytext
import numpy as np
import pytest

from thesislib.cli import _config, build_parser, main
from thesislib.qd.io.runs import variant
from thesislib.qd.studies.chapter5 import (
    THESIS_LOOP_EVALUATIONS,
    chapter5_jobs,
    chapter5_plan,
    run_config,
    search_budget,
    select,
)

N_SMOKE = 53  # runs in chapter 5's smoke plan (issue 21: the mixings on the Kicker too)
from thesislib.paths import REPO_ROOT
from thesislib.qd import make_run, run_loops
from thesislib.qd.io.runs import (
    RunsError,
    load_model,
    load_run,
    load_runs,
    missing_runs,
    run_name,
    runs_scale,
    summarise,
)

NOTEBOOK = REPO_ROOT / "notebooks" / "ch5_policy_manifold_search.md"


def test_a_loaded_run_equals_the_summary_of_the_run_in_memory(tmp_path):
    cfg = run_config("striker2d", "poms", 1, search_budget("smoke"))
    run = make_run(cfg)
    run.meta["scale"] = "smoke"
    run_loops(run, 2, tmp_path)
    mine, read = summarise(run), load_run(tmp_path, params=True)
    for key in ("cells", "values", "fitness"):
        np.testing.assert_array_equal(mine[key], read[key])
    assert json.dumps(mine["log"]) == json.dumps(read["log"])
    assert read["timing"] == mine["timing"] and read["timing"]["rollouts"] > 0
    assert (read["scale"], read["loops"], read["method"], read["mixing"]) == ("smoke", 2, "poms", "region")
    np.testing.assert_array_equal(read["params"], run.archive.params)
    model, config = load_model(tmp_path)
    assert config == cfg
    for a, b in zip(model.state_dict().values(), run.model.state_dict().values()):
        assert np.array_equal(a.numpy(), b.numpy())


def test_runs_folder_errors(tmp_path):
    with pytest.raises(RunsError, match="does not exist"):
        load_runs(tmp_path / "nowhere")
    with pytest.raises(RunsError, match="no runs under"):
        load_runs(tmp_path)
    with pytest.raises(RunsError, match="one scale"):
        runs_scale([{"scale": "smoke"}, {"scale": "full"}])
    with pytest.raises(RunsError, match="which has no manifold model"):
        cfg = run_config("striker2d", "mape-iso", 0, search_budget("smoke"))
        run_loops(make_run(cfg), 0, tmp_path / "iso")
        load_model(tmp_path / "iso")


def test_chapter5_commands_rebuild_the_notebooks_configs(capsys, tmp_path):
    jobs = chapter5_jobs(chapter5_plan("smoke"))
    assert main(["chapter5", "--scale", "smoke", "--out", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == len(jobs) == N_SMOKE
    names = set()
    for line, (config, loops) in zip(lines, jobs):
        args = build_parser().parse_args(shlex.split(line)[3:])
        assert _config(args) == (config, loops), line
        assert Path(args.out) == tmp_path / run_name(config)
        names.add(args.out)
    assert len(names) == len(jobs), "two runs would share a folder"
    assert main(["chapter5", "--scale", "smoke", "--seeds", "0", "--out", str(tmp_path)]) == 2
    assert "--seeds must be a positive integer" in capsys.readouterr().err


@pytest.mark.parametrize("argv, says", [
    (["chapter4", "--scale", "huge", "--estimate"], "--scale='huge' is not a scale; allowed values: smoke, book, full"),
    (["chapter5", "--scale", "Huge"], "--scale='Huge' is not a scale"),
    (["run", "--scale", "x", "--loops", "1"], "--scale='x' is not a scale"),
    (["chapter4", "--scale", "smoke", "--workers", "0"], "argument --workers: must be a positive integer"),
    (["chapter5", "--scale", "smoke", "--workers", "-2"], "argument --workers: must be a positive integer"),
    (["run", "--scale", "smoke", "--workers", "two"], "argument --workers: must be a positive integer"),
    (["chapter5", "--scale", "smoke", "--connect-timeout", "0"], "argument --connect-timeout: must be a positive"),
])
def test_bad_command_line_values_are_named_with_what_is_allowed(argv, says, capsys, tmp_path):
    """A wrong --scale, --workers or --connect-timeout ends with exit status 2 and one line naming the
    option and what it allows (no traceback)."""
    try:
        status = main(argv + ["--out", str(tmp_path / "out")])
    except SystemExit as exit_:  # argparse's own errors
        status = exit_.code
    err = capsys.readouterr().err
    assert status == 2 and says in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_the_full_plan_is_the_thesis_comparison():
    plan = chapter5_plan("full")
    tasks = ("walker", "kicker", "striker2d", "panda")
    assert plan.study("core-tasks").envs == tasks and plan.seeds == 5
    # Fig. 5.4: the mixings on the mixed-scale Kicker, not the normal one (issue 40)
    assert plan.study("mixing").envs == ("walker", "kicker-mixed", "striker2d", "panda")
    assert chapter5_plan("book").study("mixing").envs == ("kicker-mixed", "striker2d")
    assert plan.core.name == "core-tasks"
    jobs = chapter5_jobs(plan)
    assert len(jobs) == 4 * 9 * 5 + 4 * 4 * 5 + 2 * 2 * 5 + 4 + 1  # + the sigma sweep and the variance run
    assert all(c.n_init == 2000 and n == 50 and c.iterations_per_loop == 100 for c, n in jobs)
    with pytest.raises(ValueError, match="seeds must be a positive integer"):
        chapter5_plan("book", seeds=0)


def test_the_book_plan_gives_the_core_comparison_budgets_that_can_decide():
    plan = chapter5_plan("book")
    # issue 12 asks for 20,000 on the Kicker; at this machine's rollout speed that breaks the 45-minute book
    for env, after_init in (("kicker", 10_000), ("striker2d", 10_000)):
        study = plan.study(f"core-{env}")
        b = study.budget
        assert study.methods == ("poms", "poms-pinv", "dde", "mape-iso") and study.seeds >= 3
        assert b.batch_size * b.iterations_per_loop * b.loops >= after_init and b.loops >= 2
    jobs = chapter5_jobs(plan)
    assert len({run_name(c) for c, _ in jobs}) == len(jobs)
    core = [c for c, _ in jobs if c.env == "kicker" and c.method == "poms" and c.seed == 0][0]
    assert (core.scaling, core.sigma, core.latent, core.ae_init) == ("transpose", 0.01, 100, "xavier")
    pinv = [c for c, _ in jobs if c.env == "kicker" and c.method == "poms-pinv" and c.seed == 0][0]
    assert (pinv.scaling, pinv.sigma) == ("pinv-matched", 0.01)
    nojac = [c for c, _ in jobs if c.method == "poms-no-jacobian"][0]
    assert (nojac.scaling, nojac.mixing) == ("none", "none")
    assert {c.method for c, _ in jobs} >= {"ps-glorot", "ps-uniform", "poms-pca", "mape-isolinedd"}


def test_a_budget_factor_adds_loops_no_longer_than_the_thesis():
    """``--budget-factor K``: K times the loops, each as long as before and at most the thesis' 20,000
    evaluations, so the model is retrained as often as the thesis retrains it (not once after 50,000)."""
    for scale in ("smoke", "book"):
        plan = chapter5_plan(scale)
        for factor in (1, 5):
            longer = select(plan, ["core-kicker"], factor)
            (study,) = longer.studies
            base = plan.study("core-kicker").budget
            b = study.budget
            assert b.loops == base.loops * factor and b.iterations_per_loop == base.iterations_per_loop
            assert b.batch_size * b.iterations_per_loop <= THESIS_LOOP_EVALUATIONS
            assert b.evaluations - b.n_init == factor * (base.evaluations - base.n_init)
            assert all(n == b.loops for _, n in chapter5_jobs(longer))
    assert select(chapter5_plan("book"), ["core-kicker"], 5).core.budget.evaluations - 500 >= 100_000


@pytest.mark.long  # seconds: out of make test-fast
def test_every_method_of_a_comparison_starts_from_the_same_population():
    """Per (environment, seed), the methods of a comparison share their initial policies, and so (the
    archive's generator is keyed by the environment) their initial archive; other seeds start elsewhere."""
    plan = chapter5_plan("smoke")
    study = plan.study("core-kicker")
    starts = {}
    for config, _ in chapter5_jobs(select(plan, ["core-kicker"])):
        run = make_run(config)
        run.initialise()
        starts.setdefault(config.seed, []).append((config.method, run.archive.params[: run.archive.size].copy()))
    assert sorted(starts) == list(range(study.seeds))
    for seed, runs in starts.items():
        assert [m for m, _ in runs] == list(study.methods)
        for method, params in runs[1:]:
            assert np.array_equal(params, runs[0][1]), f"{method} starts elsewhere than {runs[0][0]} (seed {seed})"
    assert not np.array_equal(starts[0][0][1][:1], starts[1][0][1][:1])


def test_missing_runs_names_what_is_absent():
    jobs = chapter5_jobs(chapter5_plan("smoke", seeds=1))
    runs = [{"env": c.env, "method": c.method, "variant": variant(c), "seed": c.seed, "loops": n} for c, n in jobs[1:]]
    runs[0]["loops"] = 0  # unfinished
    assert missing_runs(runs, jobs) == [run_name(jobs[0][0]), run_name(jobs[1][0])]


@pytest.mark.slow
def test_notebook_04_plots_a_runs_folder_made_by_the_command_line(tmp_path, smoke_env):
    """`chapter5 --run` makes every run (and skips them when called again); the notebook reads them."""
    runs = tmp_path / "runs"
    cmd = [sys.executable, "-m", "thesislib", "chapter5", "--scale", "smoke", "--out", str(runs), "--run"]
    first = subprocess.run(cmd, env=smoke_env, capture_output=True, text=True, timeout=900)
    assert first.returncode == 0, first.stderr[-3000:]
    assert len(list(runs.rglob("state.json"))) == N_SMOKE
    again = subprocess.run(cmd, env=smoke_env, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0 and again.stdout.splitlines()[-1].startswith(f"[{N_SMOKE}/{N_SMOKE}]")
    assert "loop/s" not in again.stderr and "s/loop" not in again.stderr, "a finished run was run again"

    target = tmp_path / "04.ipynb"
    jupytext.write(jupytext.read(NOTEBOOK), target)
    env = {**smoke_env, "THESISLIB_RUNS": str(runs)}
    out = tmp_path / "executed.ipynb"
    proc = subprocess.run([sys.executable, "-m", "jupyter", "nbconvert", "--to", "notebook", "--execute",
                           "--ExecutePreprocessor.timeout=600", "--output", str(out), str(target)],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-4000:]
    cells = json.loads(out.read_text(encoding="utf-8"))["cells"]
    text = "".join("".join(o.get("text", "")) for c in cells if c["cell_type"] == "code" for o in c["outputs"])
    assert f"{N_SMOKE} runs read from" in text and "the Kicker PoMS run's own AE" in text
    assert " runs in " not in text, "the notebook ran its own runs"
    claims = json.loads((tmp_path / "results" / "smoke-runs" / "claims_ch5_policy_manifold_search.json").read_text())
    own = [c for c in claims["claims"] if "(precomputed" not in c["claim"]]  # book/precomputed/ has rows of its own
    core = [c for c in own if "in the core comparison" in c["measured"]]  # judged on the runs read from the folder
    assert core and all("runs read from THESISLIB_RUNS, smoke scale" in c["measured"] for c in core)


def test_results_from_a_runs_folder_never_mix_with_computed_ones(monkeypatch, tmp_path):
    from thesislib.paths import results_dir

    monkeypatch.setenv("THESISLIB_RESULTS", str(tmp_path))
    monkeypatch.delenv("THESISLIB_RUNS", raising=False)
    assert results_dir("book") == tmp_path / "book"
    monkeypatch.setenv("THESISLIB_RUNS", "runs/full")
    assert results_dir("book") == tmp_path / "book-runs"


def test_every_method_has_a_display_name():
    from thesislib.qd.methods.registry import DISPLAY_NAMES, METHODS, display_name

    assert set(DISPLAY_NAMES) == set(METHODS) and display_name("mape-iso") == "MAPE-Iso"
    assert display_name("mine") == "mine"  # a reader's own method keeps its name
