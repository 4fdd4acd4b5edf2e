"""Precomputed chapter-5 results: provenance recorded by `chapter5 --run`, summaries written and read back."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from thesislib.cli import main
from thesislib.paths import REPO_ROOT
from thesislib.qd.core.accounting import loop_rates
from thesislib.qd.io.precomputed import file_loops, file_studies, missing_runs, read
from thesislib.qd.io.provenance import PrecomputedError, settings_differ
from thesislib.qd.io.runs import load_runs, run_name, summary_name
from thesislib.qd.studies.chapter5 import chapter5_jobs, chapter5_plan, planned_jobs, select

REPO = REPO_ROOT
#: chapter 5's committed studies, and the parts of one made in parts (``parts/``: its finished runs)
COMMITTED = sorted((REPO / "book" / "precomputed").glob("*.json")) + sorted(
    (REPO / "book" / "precomputed" / "parts").glob("*.json"))


def _shown(path) -> str:
    """A committed file's test id: its path under book/precomputed/."""
    return path.relative_to(REPO / "book" / "precomputed").as_posix()
#: chapter 4's committed studies (thesislib.qd.studies.chapter4_files)
COMMITTED4 = sorted((REPO / "book" / "precomputed" / "chapter4").glob("*.json"))


def test_a_run_records_its_provenance_and_summaries_round_trip(tmp_path, capsys):
    runs = tmp_path / "runs"
    args = ["chapter5", "--scale", "smoke", "--study", "param-noise", "--budget-factor", "2", "--out", str(runs),
            "--run"]
    assert main(args) == 0
    assert main(args) == 0  # a second call skips the finished run and is recorded too
    prov = json.loads((runs / "provenance.json").read_text())
    assert [c["runs_done"] for c in prov["calls"]] == [1, 1] and prov["budget_factor"] == 2
    assert prov["studies"] == ["param-noise"] and prov["scale"] == "smoke"
    call = prov["calls"][0]
    assert call["command"].startswith("python -m thesislib chapter5") and call["wall_seconds"] > 0
    assert {"host", "cpus", "torch", "numpy"} <= set(call["machine"]) and call["commit"]
    m = call["machine"]  # what decides the bits (issue 19): CPU model and flags, the pins, what ran, versions
    assert m["cpu"]["model"] and m["dispatch"]["pins"]["MKL_CBWR"] == "COMPATIBLE" and m["versions"]["torch"]
    assert m["dispatch"]["torch_capability"] == "AVX2" and m["dispatch"]["mkl_cbwr"] == "COMPATIBLE"
    assert settings_differ(prov) is None  # made here, under the pins: rerunning it here gives its numbers
    out = tmp_path / "summary.json"
    assert main(["summarise", "--runs", str(runs), "--out", str(out)]) == 0
    got, provenance = read(out)
    direct = load_runs(runs)
    assert provenance == prov and len(got) == len(direct) == 1
    for a, b in zip(got, direct):
        assert a["method"] == b["method"] and a["variant"] == b["variant"] == "variance"
        for key in ("cells", "values", "fitness"):
            np.testing.assert_array_equal(a[key], b[key])
        assert a["log"] == b["log"]
    # the first summary format (log as rows, values as doubles) reads back the same
    old = tmp_path / "format1.json"
    old.write_text(json.dumps({"format": 1, "provenance": prov, "runs": [
        {k: v.tolist() if isinstance(v, np.ndarray) else v for k, v in r.items()
         if k not in ("params", "folder", "showcase")}
        for r in direct]}))
    (first,), _ = read(old)
    for key in ("cells", "values", "fitness"):
        np.testing.assert_array_equal(first[key], got[0][key])
    assert first["log"] == got[0]["log"] and json.loads(out.read_text())["format"] == 3
    (config, loops), = chapter5_jobs(select(chapter5_plan("smoke"), ["param-noise"], 2))
    assert got[0]["log"][-1]["evaluations"] == config.n_init + config.batch_size * config.iterations_per_loop * loops


def test_summaries_need_their_provenance(tmp_path, capsys):
    assert main(["summarise", "--runs", str(tmp_path), "--out", str(tmp_path / "x.json")]) == 2
    assert "has no provenance.json" in capsys.readouterr().err
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": 1, "provenance": {"format": 1, "calls": [{"command": "x"}]}, "runs": []}))
    with pytest.raises(PrecomputedError, match="call 0 of the provenance lacks 'commit'"):
        read(bad)
    assert main(["chapter5", "--scale", "smoke", "--study", "nope", "--out", str(tmp_path)]) == 2
    assert "study 'nope' is not in chapter 5's smoke plan" in capsys.readouterr().err
    assert main(["chapter5", "--scale", "smoke", "--budget-factor", "0", "--out", str(tmp_path)]) == 2
    assert "--budget-factor must be a positive integer" in capsys.readouterr().err


@pytest.mark.parametrize("path", COMMITTED or [None], ids=[_shown(p) for p in COMMITTED] or ["none-committed"])
def test_committed_summaries_match_their_provenance(path):
    """Every file under book/precomputed/ reads back, and its runs are exactly the plan its provenance names."""
    if path is None:
        pytest.skip("no precomputed results are committed yet (book/precomputed/ is empty)")
    runs, prov = read(path)
    jobs = {run_name(c): (c, n) for c, n in planned_jobs(prov, file_studies(path))}  # before issue 21: iterations
    missing = missing_runs(path)  # a study made in parts lists the runs it does not hold yet
    assert len(runs) + len(missing) == len(jobs) and set(missing) <= set(jobs)
    at_least = file_loops(path)  # written with summarise --loops: every run reached that many loops
    for r in runs:
        name = f"{r['env']}/{r['method']}{'-' + r['variant'] if r['variant'] else ''}/seed-{r['seed']}"
        config, loops = jobs[name]
        assert (r["loops"] == loops if at_least is None else min(loops, at_least) <= r["loops"] <= loops)
        assert r["scale"] == prov["scale"]
        per_loop = config.batch_size * config.iterations_per_loop
        assert r["log"][-1]["evaluations"] == config.n_init + per_loop * r["loops"]
        assert r["log"][-1]["size"] == len(r["cells"])


@pytest.mark.parametrize("path", COMMITTED or [None], ids=[_shown(p) for p in COMMITTED] or ["none-committed"])
def test_committed_summaries_say_whether_their_numeric_settings_are_these(path):
    """A committed file made under other numeric settings (before the pins, other pins, other library
    versions) is reported plainly: its numbers are then not what a rerun here would give."""
    if path is None:
        pytest.skip("no precomputed results are committed yet")
    _, prov = read(path)
    note = settings_differ(prov)
    if note is not None:
        import warnings

        warnings.warn(f"{path.name}: {note}", stacklevel=1)
    assert note is None or "Rerunning it here gives other numbers" in note


#: the most a committed results file may weigh (issue 41: curves at loop resolution, final archives as bytes)
MAX_COMMITTED_BYTES = 5_000_000


@pytest.mark.parametrize("path", COMMITTED + COMMITTED4, ids=[_shown(p) for p in COMMITTED + COMMITTED4])
def test_every_committed_results_file_stays_under_5_mb(path):
    """A results file is a summary a reader's clone carries, not a run folder: at most 5 MB each."""
    assert path.stat().st_size <= MAX_COMMITTED_BYTES, (
        f"{path.name} weighs {path.stat().st_size / 1e6:.2f} MB, above the {MAX_COMMITTED_BYTES / 1e6:g} MB a "
        "committed file may have: write it with summarise --resolution loop")


def test_a_provenance_from_other_settings_is_named():
    old = {"calls": [{"commit": "ad580e5", "machine": {"host": "h", "cpus": 2}}]}
    assert "recorded no numeric settings" in settings_differ(old)
    from thesislib import dispatch

    other = {"calls": [{"commit": "abc", "machine": {**dispatch.provenance(),
                                                     "problems": ["torch runs its AVX512 kernels, not AVX2"]}}]}
    assert "AVX512 kernels" in settings_differ(other)
    same = {"calls": [{"commit": "abc", "machine": dispatch.provenance()}]}
    assert settings_differ(same) is None


def test_a_call_records_the_commit_its_runs_started_from(tmp_path):
    """A commit made while a long call runs is not the code its runs imported: the call passes the
    commit it read when it started."""
    import datetime as dt

    from thesislib.qd.io.provenance import record_call

    path = record_call(tmp_path, ["chapter5", "--run"], dt.datetime.now(dt.timezone.utc), 1.0, 1, 0,
                       code_commit="0123abc")
    assert json.loads(path.read_text())["calls"][0]["commit"] == "0123abc"


@pytest.mark.parametrize("path", COMMITTED4 or [None], ids=[p.name for p in COMMITTED4] or ["none-committed"])
def test_committed_chapter4_studies_match_their_provenance(path):
    """Every chapter-4 file reads back and holds exactly its plan's collections, finished, with every
    model of the conditions studied; a study made in parts holds some and lists the others as missing."""
    if path is None:
        pytest.skip("no chapter-4 study is committed yet")
    from thesislib.qd.studies import chapter4_files as ch4_files
    from thesislib.qd.studies.chapter4 import study_folder, study_jobs

    entries, prov, missing = ch4_files.read_partial(path)
    plan = ch4_files.plan_of(prov)
    expected = {(st.name, study_folder(st, c)): (st, c) for st in plan.studies for c, _ in study_jobs(st)}
    held = [(e["study"], e["folder"]) for e in entries]
    assert len(set(held)) == len(held) and not set(missing) & {f for _, f in held}
    assert sorted(held + [(f.split("/", 1)[0], f) for f in missing]) == sorted(expected)
    if missing:  # made in parts: only a study run to a stop size may be (each summary is its own)
        assert all(expected[k][0].stop_size is not None for k in held)
        with pytest.raises(PrecomputedError, match="made in parts"):
            ch4_files.read(path)
    for e in entries:
        st, config = expected[(e["study"], e["folder"])]
        assert (e["condition"], e["seed"]) == (config.add_condition, config.seed)
        assert e["evaluations"] == e["log"][-1][0] and e["log"][-1][1] == e["size"]
        if st.stop_size is None:
            assert e["evaluations"] == st.budget.evaluations
        else:  # run until it held stop_size elites, at the first checkpoint that did (or to the budget's end)
            per_loop = st.checkpoint_every * st.budget.batch_size
            assert (e["evaluations"] - st.budget.n_init) % per_loop == 0 and e["evaluations"] <= st.budget.evaluations
            assert e["size"] >= st.stop_size or e["evaluations"] == st.budget.evaluations
            before = [size for ev, size in e["log"] if ev == e["evaluations"] - per_loop]
            assert e["evaluations"] == st.budget.n_init or before[0] < st.stop_size
        assert e["n_equal"] <= e["size"]
        if st.stop_size is not None:  # sigma over the stop size's number of elites: a summary of its own
            assert e["n_equal"] == min(st.stop_size, e["size"])
        assert set(e["models"]) == (set(st.models) if e["condition"] in st.studied else set())
    note = settings_differ(prov)
    assert note is None or "Rerunning it here gives other numbers" in note


@pytest.mark.slow
def test_runs_whose_behaviour_values_are_not_float32s_round_trip_exactly(tmp_path):
    """The Walker's descriptor (means of float32 positions) and the Panda's are doubles: format 3 stores
    them as float64 bytes (the Box2D tasks' as float32 bytes), and every field of every run reads back as
    load_runs gives it."""
    import math

    runs = tmp_path / "runs"
    assert main(["chapter5", "--scale", "smoke", "--study", "pairs", "--out", str(runs), "--run"]) == 0
    out = tmp_path / "pairs.json"
    assert main(["summarise", "--runs", str(runs), "--out", str(out)]) == 0
    stored = {(r["env"], r["method"]): r["encoded"] for r in json.loads(out.read_text())["runs"]}
    assert stored[("walker", "mape-iso")]["values"][0] == "<f8"  # the Walker's values are doubles, stored as such
    assert stored[("panda", "mape-iso")]["fitness"][0] == "<f8"
    got, _ = read(out)
    direct = {(r["env"], r["method"]): r for r in load_runs(runs)}

    def same(x, y):
        if isinstance(x, float) and math.isnan(x):
            return isinstance(y, float) and math.isnan(y)
        if isinstance(x, dict):
            return x.keys() == y.keys() and all(same(x[k], y[k]) for k in x)
        if isinstance(x, list):
            return len(x) == len(y) and all(same(u, v) for u, v in zip(x, y))
        return x == y

    for r in got:
        d = direct[(r["env"], r["method"])]
        for key in ("cells", "values", "fitness"):
            assert r[key].dtype == np.asarray(d[key]).dtype and r[key].shape == np.shape(d[key]), (r["env"], key)
            np.testing.assert_array_equal(r[key], d[key])
        assert same(r["log"], d["log"]), r["env"]


def test_format_3_stores_the_final_elites_as_their_bytes_and_refuses_other_dtypes(tmp_path):
    """The final archive's fitness and values as base64 of their bytes: the same arrays back, about half the
    size of format 2's decimals; an encoded field that names another dtype, or whose bytes do not fit its
    shape, is refused by name."""
    from thesislib.qd.io import precomputed

    rng = np.random.default_rng(3)
    fitness = -rng.uniform(1e4, 4e4, 5000)  # the Kicker's energies: 17 significant digits as decimals
    values = rng.uniform(0, 60, (5000, 2)).astype(np.float32).astype(np.float64)
    summary = {"env": "kicker", "method": "mape-iso", "seed": 0, "cells": np.arange(5000), "values": values,
               "fitness": fitness, "log": [{"evaluations": 1, "coverage": 0.5}]}
    stored = precomputed._jsonable(summary)
    assert stored["encoded"] == {"values": ["<f4", [5000, 2]], "fitness": ["<f8", [5000]]}
    decimals = len(json.dumps([float(str(x)) for x in values.astype(np.float32).ravel()])) + len(json.dumps(
        fitness.tolist()))
    assert len(stored["values"]) + len(stored["fitness"]) < 0.6 * decimals
    back = precomputed._expanded(json.loads(json.dumps(stored)), 3)
    np.testing.assert_array_equal(back["fitness"], fitness)
    np.testing.assert_array_equal(back["values"], values)
    bad = json.loads(json.dumps(stored))
    bad["encoded"]["fitness"] = ["|O", [5000]]
    with pytest.raises(ValueError, match="dtype must be one of <f8, <f4; got '|O'"):
        precomputed._expanded(bad, 3)
    short = json.loads(json.dumps(stored))
    short["encoded"]["fitness"] = ["<f8", [5001]]
    with pytest.raises(ValueError, match=r"shape \[5001\] and dtype <f8 holds 40000 bytes"):
        precomputed._expanded(short, 3)


def test_a_collection_committed_by_two_studies_has_the_same_log_where_both_ran():
    """``thousand`` runs ``large``'s collections on (the same configurations and random streams): where
    both files hold a collection, the shorter log is the start of the longer one, evaluation for evaluation
    and elite for elite. ``large`` was made on one machine, ``thousand`` (from scratch, not from ``large``'s
    checkpoints: a study seeded so says so in its provenance, and is not compared) on others, so this is
    the numeric pins at work across CPUs."""
    from thesislib.qd.studies import chapter4_files as ch4_files

    logs = {}
    for path in COMMITTED4:
        entries, prov, _ = ch4_files.read_partial(path)
        if "seeded_from" in prov:
            continue
        for e in entries:  # the folder without the study's name: the collection's configuration
            logs.setdefault(e["folder"].split("/", 1)[1], []).append((path.name, e["log"]))
    pairs = {k: v for k, v in logs.items() if len(v) > 1}
    if not pairs:
        pytest.skip("no collection is committed by two studies made apart")
    for folder, found in pairs.items():
        found.sort(key=lambda x: len(x[1]))
        for (name, log), (longer_name, longer) in zip(found, found[1:]):
            assert longer[:len(log)] == log, f"{name} and {longer_name} differ on {folder}"


def test_a_chapter5_run_committed_by_two_files_has_the_same_log_where_both_logged():
    """Two studies may plan the same run but for its label (``thesis-kicker``'s MAPE-Iso is ``diagnose-shape``'s,
    issue 41): where two files hold such a run, its archive's size, fitness sum and coverage agree at every
    evaluation count both logged (a file at loop resolution logs the ends of the loops only). The files
    were made on different days, commits and runs folders, so this checks that a run is its configuration
    (``parts/thesis-kicker.json``'s runs, made again from loop 0 after the interim's folder was lost, against
    the interim's first 15 loops)."""
    from dataclasses import replace

    #: files whose runs with a model were made by an earlier build of its training, which the later files rerun
    made_apart = {"kicker-5x.json": "trained with the unfused Adam of before issue 38 (other rounding; "
                                    "diagnose-control reruns its PoMS)"}
    logs = {}
    for path in COMMITTED:
        jobs = planned_jobs(read(path)[1], file_studies(path))
        if jobs is None:
            continue
        by_name = {run_name(c): replace(c, label="") for c, _ in jobs}
        for r in read(path)[0]:
            config = by_name[f"{r['env']}/{r['method']}{'-' + r['variant'] if r['variant'] else ''}/seed-{r['seed']}"]
            if _shown(path) in made_apart and config.uses_model:
                continue
            logs.setdefault(config, []).append((_shown(path), {e["evaluations"]: (e["size"], e["fitness_sum"],
                                                                                     e["coverage"]) for e in r["log"]}))
    pairs = {k: v for k, v in logs.items() if len(v) > 1}
    if not pairs:
        pytest.skip("no chapter-5 run is committed by two files")
    for config, found in pairs.items():
        for (name, a), (other, b) in zip(found, found[1:]):
            common = sorted(set(a) & set(b))
            assert len(common) >= 2, f"{name} and {other} share no logged count on {config.method} seed {config.seed}"
            assert [a[k] for k in common] == [b[k] for k in common], (
                f"{name} and {other} differ on {config.env}/{config.method} seed {config.seed}")


def test_the_wall_time_of_calls_that_overlap_counts_their_overlap_once():
    from thesislib.qd.io.provenance import wall_seconds

    def call(a, b):
        return {"started": f"2026-12-17T{a}+00:00", "finished": f"2026-12-17T{b}+00:00"}

    # two collections side by side (10:00-11:00 and 10:30-11:30), a gap, then one more (13:00-13:10)
    calls = [call("13:00:00", "13:10:00"), call("10:00:00", "11:00:00"), call("10:30:00", "11:30:00")]
    assert wall_seconds(calls) == 90 * 60 + 10 * 60
    assert wall_seconds(calls + [call("10:05:00", "10:06:00")]) == 100 * 60  # inside another: nothing added
    assert wall_seconds([]) == 0


@pytest.mark.parametrize("path", COMMITTED4 or [None], ids=[p.name for p in COMMITTED4] or ["none-committed"])
def test_the_precomputed_training_figure_draws_every_trained_collection(path):
    """One panel per condition the models were trained on, a training and a held-out curve per seed's
    collection, each as long as the epochs it trained; a study without models draws nothing."""
    if path is None:
        pytest.skip("no chapter-4 study is committed yet")
    import matplotlib.pyplot as plt

    from thesislib.qd.studies import chapter4_files as ch4_files
    from thesislib.qd.studies.chapter4_report import precomputed_training_figure

    entries, _, _ = ch4_files.read_partial(path)
    trained = [e for e in entries if "ae-fc" in e["models"]]
    fig = precomputed_training_figure({path.name: entries})
    try:
        if not trained:
            assert fig is None
            return
        conditions = list(dict.fromkeys(e["condition"] for e in trained))
        assert len(fig.axes) == len(conditions)
        for ax, c in zip(fig.axes, conditions):
            mine = [e["models"]["ae-fc"] for e in trained if e["condition"] == c]
            assert [len(line.get_xdata()) for line in ax.get_lines()] == [m["epochs"] for m in mine for _ in (0, 1)]
            assert ax.get_title().startswith(c)
    finally:
        plt.close("all")
    assert precomputed_training_figure({path.name: [{**e, "models": {}} for e in entries]}) is None


@pytest.mark.parametrize("path", COMMITTED4 or [None], ids=[p.name for p in COMMITTED4] or ["none-committed"])
def test_the_precomputed_size_figure_draws_every_condition_once_in_one_legend(path):
    """Two panels per committed study (size against evaluations, then the final sizes or the evaluations
    to the stop size), a median curve per add condition, and one legend below them all that names each
    condition once, whatever the number of studies."""
    if path is None:
        pytest.skip("no chapter-4 study is committed yet")
    import matplotlib.pyplot as plt

    from thesislib.qd.studies import chapter4_files as ch4_files
    from thesislib.qd.studies.chapter4_report import precomputed_figure

    entries, _, _ = ch4_files.read_partial(path)
    conditions = list(dict.fromkeys(e["condition"] for e in entries))
    try:
        for n in (1, 2):
            fig = precomputed_figure({f"{path.stem}-{k}.json": entries for k in range(n)})
            assert len(fig.axes) == 2 * n
            assert [ax.get_legend() for ax in fig.axes] == [None] * (2 * n)
            (legend,) = fig.legends
            assert [t.get_text() for t in legend.get_texts()] == conditions
            assert [line.get_label() for line in fig.axes[0].get_lines()
                    if not line.get_label().startswith("_")] == conditions
            assert fig.axes[0].get_title() == f"{path.stem}-0: size against evaluations"
            plt.close(fig)
    finally:
        plt.close("all")


@pytest.mark.long  # seconds: out of make test-fast
def test_a_chapter5_study_made_in_parts_lists_what_it_lacks(tmp_path, capsys):
    """A pilot (``--loops``) stops every run early; a file written then holds only finished runs and lists
    the others; the same command without ``--loops`` continues them (issue 39's diagnosis)."""
    runs, out = tmp_path / "runs", tmp_path / "diagnose.json"
    base = ["chapter5", "--scale", "smoke", "--study", "diagnose-shape", "--seeds", "1", "--out", str(runs)]
    assert main(base + ["--loops", "0", "--run"]) == 2
    assert "--loops must be a positive integer" in capsys.readouterr().err
    assert main(base + ["--loops", "1", "--run"]) == 0
    capsys.readouterr()
    assert main(["summarise", "--runs", str(runs), "--out", str(out)]) == 2  # no finished run to write yet
    assert "none of its runs has finished the loops of its plan yet (2 to go)" in capsys.readouterr().err
    # the runs at the budget the pilot stopped them at (a row at the largest budget that fits): complete there
    assert main(["summarise", "--runs", str(runs), "--loops", "1", "--out", str(out)]) == 0
    assert "holds every run of its plan" in capsys.readouterr().out
    assert file_loops(out) == 1 and missing_runs(out) == [] and all(r["loops"] == 1 for r in read(out)[0])
    assert main(["summarise", "--runs", str(runs), "--loops", "0", "--out", str(out)]) == 2
    assert "--loops must be a positive integer; got 0" in capsys.readouterr().err
    assert main(base + ["--run"]) == 0
    assert main(["summarise", "--runs", str(runs), "--loops", "1", "--out", str(out)]) == 0  # past it: their own
    assert all(r["loops"] > 1 for r in read(out)[0])  # the whole runs, written at their own loops
    assert file_loops(out) == 1
    assert main(["summarise", "--runs", str(runs), "--out", str(out)]) == 0
    assert "holds every run of its plan" in capsys.readouterr().out
    got, prov = read(out)
    assert file_loops(out) is None and missing_runs(out) == []
    assert sorted(r["variant"] for r in got) == ["thesis-shape", "thesis-shape"]
    (study,) = select(chapter5_plan("smoke", seeds=1), ["diagnose-shape"]).studies
    assert all(r["loops"] == study.budget.loops for r in got)
    assert [c["command"].endswith("--loops 1 --run") for c in prov["calls"]] == [True, False]
    assert all(e["operators"] is not None for r in got for e in r["log"])  # the counts are in the file
    # a second study into the same folder; each file holds the studies it names, and lacks only theirs
    control = ["chapter5", "--scale", "smoke", "--study", "diagnose-control", "--seeds", "1", "--out", str(runs)]
    assert main(control + ["--loops", "1", "--run"]) == 0
    part = tmp_path / "diagnose-shape.json"
    assert main(["summarise", "--runs", str(runs), "--study", "diagnose-shape", "--out", str(part)]) == 0
    assert "holds every run of its plan" in capsys.readouterr().out
    assert sorted(r["variant"] for r in read(part)[0]) == ["thesis-shape", "thesis-shape"]
    assert file_studies(part) == ["diagnose-shape"] and file_studies(out) is None
    thin = tmp_path / "thin.json"  # a row per loop: the same loops' counts, the same final archive
    assert main(["summarise", "--runs", str(runs), "--study", "diagnose-shape", "--resolution", "loop",
                 "--out", str(thin)]) == 0
    assert (json.loads(thin.read_text())["resolution"] == "loop"
            and json.loads(part.read_text())["resolution"] == "iteration")
    for a, b in zip(read(thin)[0], read(part)[0]):
        assert len(a["log"]) == a["loops"] + 1 and a["log"][-1] == b["log"][-1] | {"added": a["log"][-1]["added"],
               "replaced": a["log"][-1]["replaced"], "operators": a["log"][-1]["operators"],
               "mixing_ratio": a["log"][-1]["mixing_ratio"], "failed": a["log"][-1]["failed"]}
        assert loop_rates(a["log"]) == loop_rates(b["log"])
        np.testing.assert_array_equal(a["values"], b["values"])
    assert main(["summarise", "--runs", str(runs), "--study", "diagnose-control", "--out", str(out)]) == 2
    assert "none of its runs has finished the loops of its plan yet (1 to go)" in capsys.readouterr().err
    assert main(["summarise", "--runs", str(runs), "--out", str(out)]) == 0  # the whole folder: 2 held, 1 missing
    assert "lacks 1 runs of its plan" in capsys.readouterr().out and missing_runs(out) == ["kicker/poms-rerun/seed-0"]
    assert main(["summarise", "--runs", str(runs), "--study", "diagnose", "--out", str(out)]) == 2
    assert ("study 'diagnose': the folder's recorded plans hold diagnose-shape, diagnose-control"
            in capsys.readouterr().err)


def test_calls_of_other_studies_into_one_folder_plan_their_union():
    """Each call records its plan; summarise plans the union of its calls' plans (a study made in parts)."""
    one = {"scale": "smoke", "studies": ["diagnose-control"], "budget_factor": 1, "budget_factor_multiplies": "loops",
           "seeds": 1}
    two = dict(one, studies=["diagnose-shape"], seeds=2)
    prov = {"calls": [{"plan": one}, {"plan": two}], **two}
    names = sorted(run_name(c) for c, _ in planned_jobs(prov))
    assert names == ["kicker/mape-iso-thesis-shape/seed-0", "kicker/mape-iso-thesis-shape/seed-1",
                     "kicker/poms-rerun/seed-0", "kicker/poms-thesis-shape/seed-0", "kicker/poms-thesis-shape/seed-1"]
    old = {"calls": [{}, {"plan": one}], **two}  # a call recorded before calls kept their plan: the folder's last
    assert len(planned_jobs(old)) == 5 and planned_jobs({"calls": [{}]}) is None
    assert [run_name(c) for c, _ in planned_jobs(prov, ["diagnose-control"])] == ["kicker/poms-rerun/seed-0"]
    with pytest.raises(ValueError, match="study 'nope': the folder's recorded plans hold "
                                         "diagnose-control, diagnose-shape"):
        planned_jobs(prov, ["nope"])


def test_a_shown_command_hides_the_folders_of_the_machine_that_ran_it():
    from thesislib.qd.io.provenance import shown_command

    assert shown_command({"command": "python -m thesislib chapter5 --out /work/runs/diag --run"}) == \
        "python -m thesislib chapter5 --out RUNS --run"
    assert shown_command({"command": "python -m thesislib summarise --runs=/x/k5 --out book/precomputed/k.json"}) == \
        "python -m thesislib summarise --runs RUNS --out book/precomputed/k.json"


def test_a_files_calls_are_shown_without_the_machines_folders_one_row_per_stretch_of_one_command():
    from thesislib.qd.io.provenance import CALLS_COLUMNS, calls_rows

    def call(command, commit, started, finished, wall, host="vm"):
        return {"command": command, "commit": commit, "started": started, "finished": finished,
                "wall_seconds": wall, "machine": {"host": host, "cpus": 2}}

    run = "python -m thesislib chapter5 --study thesis-kicker --out /work/runs/tk --run"
    commit = "268f6188d571e75076f674b4558041e54fe03949"
    calls = [call(run, commit, "2026-12-25T01:51:31+00:00", "2026-12-25T04:55:00+00:00", 11004.1),
             call(run, commit, "2026-12-25T01:51:51+00:00", "2026-12-25T05:00:00+00:00", 11289.0),  # side by side
             call("python -m thesislib summarise --runs /work/runs/tk --out book/precomputed/x.json", "b409c07",
                  "2026-12-25T05:00:00+00:00", "2026-12-25T05:01:30+00:00", 90.0),
             call(run, commit, "2026-12-25T06:00:00+00:00", "2026-12-25T07:00:00+00:00", 3600.0),  # again, after
             # another command: a row of its own
             call(run, commit, "2026-12-25T07:00:00+00:00", "2026-12-25T07:30:00+00:00", 1800.0, host="other")]
    rows = calls_rows(calls)
    assert len(CALLS_COLUMNS) == len(rows[0]) == 7
    assert rows[0] == ("0\u20131", "python -m thesislib chapter5 --study thesis-kicker --out RUNS --run",
                       "268f6188d571", "2026-12-25 01:51", "2026-12-25 05:00", "3.1 h", "vm, 2 CPUs")
    assert rows[1][:2] == ("2", "python -m thesislib summarise --runs RUNS --out book/precomputed/x.json")
    assert rows[1][5] == "0.03 h"  # two decimals below an hour
    assert [r[0] for r in rows] == ["0\u20131", "2", "3", "4"]  # another machine: a row of its own
    assert rows[3][6] == "other, 2 CPUs"


@pytest.mark.long  # seconds: out of make test-fast
def test_a_chapter5_study_merged_from_two_folders_equals_it_made_in_one(tmp_path, capsys):
    """``summarise --merge`` for chapter 5 (issue 41): a part committed from one runs folder, which is then
    lost, and the rest made in a fresh folder give the file of the study made in one; a run in both must
    hold the same results, and a part written otherwise or of another plan is refused, naming why."""
    def make(folder, drop=None):
        assert main(["chapter5", "--scale", "smoke", "--study", "thesis-kicker", "--seeds", "1", "--out",
                     str(folder), "--run"]) == 0
        if drop:  # a run that had not finished when the part was written
            shutil.rmtree(folder / drop)
    make(tmp_path / "a", drop="kicker/poms-authors-bookkeeping-thesis-budget/seed-0")
    part = tmp_path / "part.json"
    merge = ["summarise", "--merge", "--resolution", "loop", "--out", str(part), "--runs"]
    assert main(merge + [str(tmp_path / "a")]) == 0
    assert "lacks 1 runs of its plan" in capsys.readouterr().out
    assert missing_runs(part) == ["kicker/poms-authors-bookkeeping-thesis-budget/seed-0"]
    make(tmp_path / "b")  # the folder of part a lost: the study made again in a fresh one
    whole = tmp_path / "whole.json"
    assert main(["summarise", "--resolution", "loop", "--runs", str(tmp_path / "b"), "--out", str(whole)]) == 0
    # a part written otherwise than the file is refused before anything is written
    assert main(["summarise", "--merge", "--out", str(part), "--runs", str(tmp_path / "b")]) == 2
    assert "resolution 'loop' there, 'iteration' here" in capsys.readouterr().err
    before = part.read_bytes()
    assert main(merge + [str(tmp_path / "b")]) == 0
    assert "holds every run of its plan" in capsys.readouterr().out and missing_runs(part) == []
    got, prov = read(part)
    want, want_prov = read(whole)
    assert [summary_name(r) for r in got] == [summary_name(r) for r in want]  # the plan's order
    for a, b in zip(got, want):
        for key in ("cells", "values", "fitness"):
            np.testing.assert_array_equal(a[key], b[key])
        assert a["log"] == b["log"]
    a_calls = json.loads((tmp_path / "a" / "provenance.json").read_text())["calls"]
    assert [c["id"] for c in prov["calls"]] == [c["id"] for c in [*a_calls, *want_prov["calls"]]]
    # merged again: nothing new, the same runs and calls
    assert main(merge + [str(tmp_path / "b")]) == 0
    assert read(part)[1]["calls"] == prov["calls"] and len(read(part)[0]) == 3
    # a run whose results differ from the file's is named, and the file is left as it was
    data = json.loads(before)
    data["runs"][0]["log"]["data"][data["runs"][0]["log"]["columns"].index("coverage")][-1] += 0.01
    part.write_text(json.dumps(data))
    assert main(merge + [str(tmp_path / "b")]) == 2
    assert "run kicker/mape-iso-thesis-budget/seed-0 differs between" in capsys.readouterr().err
    # parts run under other numeric settings, or of another plan, are not merged
    data = json.loads(before)
    data["provenance"]["calls"][0]["machine"]["versions"]["torch"] = "0.0"
    part.write_text(json.dumps(data))
    assert main(merge + [str(tmp_path / "b")]) == 2
    assert "other numeric settings" in capsys.readouterr().err
    data = json.loads(before)
    data["provenance"]["seeds"] = 2
    part.write_text(json.dumps(data))
    assert main(merge + [str(tmp_path / "b")]) == 2
    assert "holds runs of another plan" in capsys.readouterr().err
    data = json.loads(before)
    data["runs"][0]["seed"] = 9  # a run its plan does not hold
    part.write_text(json.dumps(data))
    assert main(merge + [str(tmp_path / "b")]) == 2
    assert "holds runs this folder's plan does not: kicker/mape-iso-thesis-budget/seed-9" in capsys.readouterr().err
