"""``python -m thesislib chapter4``: its commands, runs, resume, failures, provenance and summaries (smoke scale)."""

from __future__ import annotations

import json
import shlex
from pathlib import Path

import numpy as np
import pytest

from thesislib.cli import _chapter4_jobs, build_parser, main
from thesislib.qd.io import checkpoints
from thesislib.qd.io.provenance import PrecomputedError
from thesislib.qd.studies import chapter4_files as ch4_files
from thesislib.qd.studies.batch import Batch, start_or_resume
from thesislib.qd.studies.chapter4 import (
    chapter4_jobs,
    chapter4_plan,
    collection_budget,
    collection_run,
    model_jobs,
    run_collection,
    select4,
    study_folder,
    study_jobs,
)

SMOKE = ["--scale", "smoke", "--study", "large"]


def _study():
    return chapter4_plan("smoke").study("large")


def test_chapter4_prints_one_command_per_collection_then_the_model_stage(capsys, tmp_path):
    """Each printed line runs exactly its collection (through the same Batch as ``--run``), the last the
    model stage."""
    plan = chapter4_plan("smoke")
    assert main(["chapter4", "--scale", "smoke", "--out", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    jobs = chapter4_jobs(plan)
    assert len(lines) == len(jobs) + 2  # the collections, then a comment and the model stage's command
    for line, (study, config, loops) in zip(lines, jobs):
        args = build_parser().parse_args(shlex.split(line)[3:])
        assert args.run and args.study == [study.name] and Path(args.out) == tmp_path, line
        chosen = _chapter4_jobs(select4(plan, args.study), args.collection)
        assert [(st.name, job) for st, js in chosen for job in js] == [(study.name, (config, loops))], line
    assert lines[-1].endswith("--run --stage models") and f"({len(model_jobs(plan))} jobs)" in lines[-2]


def test_a_collection_option_is_checked(capsys, tmp_path):
    for bad in ("fitness", "fitness/9", "nope/0", "fitness/x", "fitness/²"):
        assert main(["chapter4", *SMOKE, "--collection", bad, "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err
        assert "--collection must be CONDITION/SEED" in err and repr(bad) in err


@pytest.mark.long  # seconds: out of make test-fast
def test_a_command_line_collection_is_the_notebooks_collection(tmp_path):
    """The notebook's run_collection and the checkpointed run in loops give the same archive."""
    st = chapter4_plan("smoke").study("collections")
    config, loops = study_jobs(st)[5]
    archive, log = run_collection(st.env, config.add_condition, config.seed, collection_budget("smoke"))
    run = start_or_resume(tmp_path / "c", config, loops, build=collection_run)
    assert np.array_equal(run.archive.params, archive.params) and [e.size for e in run.log] == [e.size for e in log]


def _run(tmp_path, *extra) -> int:
    return main(["chapter4", *SMOKE, "--out", str(tmp_path), "--run", *extra])


@pytest.mark.slow
def test_run_resumes_continues_past_a_failure_records_provenance_and_summarises(tmp_path, capsys):
    st = _study()
    jobs = study_jobs(st)
    # an unfinished collection (stopped after its first loop) and a damaged one
    unfinished, loops = jobs[0]
    start_or_resume(tmp_path / study_folder(st, unfinished), unfinished, 1, build=collection_run)
    damaged = tmp_path / study_folder(st, jobs[1][0])
    damaged.mkdir(parents=True)
    (damaged / "state.json").write_text("{not json")
    assert _run(tmp_path) == 1
    err = capsys.readouterr().err
    assert f"{study_folder(st, jobs[1][0])}: " in err
    assert "damaged" in err and "jobs failed (the others are done)" in err
    # the resumed collection equals an uninterrupted one
    resumed = checkpoints.resume(tmp_path / study_folder(st, unfinished))
    whole = start_or_resume(tmp_path / "whole", unfinished, loops, build=collection_run)
    assert resumed.loop == loops and np.array_equal(resumed.archive.params, whole.archive.params)
    # the model jobs of the damaged collection failed, the others are written
    written = [j for j in model_jobs(select4(chapter4_plan("smoke"), ["large"])) if (tmp_path / j[2]).exists()]
    assert len(written) == len(model_jobs(select4(chapter4_plan("smoke"), ["large"]))) - len(st.models)
    with pytest.raises(PrecomputedError, match="missing"):
        ch4_files.write(tmp_path, tmp_path / "ch4.json")
    # repaired, a second call runs only what is left
    for p in damaged.iterdir():
        p.unlink()
    damaged.rmdir()
    assert _run(tmp_path) == 0
    prov = json.loads((tmp_path / "provenance.json").read_text())
    assert prov["kind"] == "chapter4" and prov["studies"] == ["large"] and len(prov["calls"]) == 2
    call = prov["calls"][-1]
    assert call["command"].startswith("python -m thesislib chapter4 --scale smoke") and call["runs_failed"] == 0
    assert {"commit", "started", "finished", "wall_seconds", "machine"} <= set(call)
    out = tmp_path / "ch4.json"
    assert main(["summarise", "--runs", str(tmp_path), "--out", str(out)]) == 0
    entries, provenance = ch4_files.read(out)
    assert len(entries) == st.collections and provenance["calls"] == prov["calls"]
    studied = [e for e in entries if e["condition"] in st.studied]
    assert all(set(e["models"]) == set(st.models) for e in studied)
    assert all(e["n_equal"] == min(x["size"] for x in entries) for e in entries)
    # each collection's own seconds, as its checkpoint summed them over both calls
    assert all(set(e["timing"]) == {"rollouts", "other"} and e["timing"]["rollouts"] > 0 for e in entries)
    assert out.stat().st_size < 200_000
    assert "params" not in out.read_text()


def test_a_summary_without_provenance_or_of_another_kind_is_refused(tmp_path):
    with pytest.raises(PrecomputedError, match="provenance"):
        ch4_files.write(tmp_path, tmp_path / "x.json")
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "chapter4-1", "provenance": {"format": 1, "calls": []}, "collections": []}))
    with pytest.raises(PrecomputedError, match="records no call"):
        ch4_files.read(bad)


def test_chapter4_options_are_checked(capsys, tmp_path):
    assert main(["chapter4", "--scale", "smoke", "--study", "nope", "--out", str(tmp_path)]) == 2
    assert "study 'nope' is not in chapter 4's smoke plan" in capsys.readouterr().err
    assert main(["chapter4", "--scale", "smoke", "--budget-factor", "0", "--out", str(tmp_path)]) == 2
    assert "--budget-factor must be a positive integer" in capsys.readouterr().err


@pytest.mark.long  # seconds: out of make test-fast
def test_a_stop_size_collection_is_the_fixed_budget_run_cut_where_it_first_held_that_many(tmp_path):
    st = chapter4_plan("smoke").study("thousand")
    config, loops = study_jobs(st)[0]
    Batch([(config, loops)], tmp_path / "thousand", "smoke", build=collection_run, stop_size=st.stop_size).run()
    stopped = checkpoints.resume(tmp_path / study_folder(st, config))
    assert stopped.finished and stopped.stop_size == st.stop_size and stopped.loop < loops
    sizes = [e.size for e in stopped.log]  # the initial batch, then one entry per iteration
    per_loop = config.iterations_per_loop
    assert sizes[-1] >= st.stop_size and sizes[-1 - per_loop] < st.stop_size  # the first checkpoint that held it
    whole = start_or_resume(tmp_path / "whole", config, stopped.loop, build=collection_run)
    assert np.array_equal(whole.archive.params, stopped.archive.params)
    # a collection checkpointed without a stop size (the `large` study's) continues and stops at the same loop
    old = tmp_path / "old" / "thousand"
    start_or_resume(old / study_folder(st, config).split("/", 1)[1], config, 1, build=collection_run)
    Batch([(config, loops)], old, "smoke", build=collection_run, stop_size=st.stop_size).run()
    again = checkpoints.resume(old / study_folder(st, config).split("/", 1)[1])
    assert again.loop == stopped.loop and np.array_equal(again.archive.params, stopped.archive.params)


def test_a_checkpoint_with_a_bad_stop_size_is_refused(tmp_path):
    st = chapter4_plan("smoke").study("thousand")
    config, _ = study_jobs(st)[0]
    start_or_resume(tmp_path, config, 1, build=collection_run, stop_size=st.stop_size)
    assert checkpoints.resume(tmp_path).stop_size == st.stop_size
    state = json.loads((tmp_path / "state.json").read_text())
    state["stop_size"] = "many"
    (tmp_path / "state.json").write_text(json.dumps(state))
    with pytest.raises(checkpoints.CheckpointError, match="stop_size"):
        checkpoints.resume(tmp_path)


@pytest.mark.slow
def test_a_stop_size_study_runs_trains_and_summarises(tmp_path):
    st = chapter4_plan("smoke").study("thousand")
    assert main(["chapter4", "--scale", "smoke", "--study", "thousand", "--out", str(tmp_path), "--run"]) == 0
    out = tmp_path / "ch4.json"
    assert main(["summarise", "--runs", str(tmp_path), "--out", str(out)]) == 0
    entries, provenance = ch4_files.read(out)
    assert provenance["studies"] == ["thousand"] and len(entries) == st.collections
    assert all(e["size"] >= st.stop_size and e["evaluations"] < st.budget.evaluations for e in entries)
    assert all(set(e["models"]) == set(st.models) for e in entries if e["condition"] in st.studied)
    # its rows compare sizes after the fewest evaluations any collection ran, and give each one's evaluations
    # to the stop size. A smoke study has fewer conditions and seeds than any declared design (the designs
    # declare the committed files, tests/qd/test_chapter4_claims.py), so its rows are recorded, not judged:
    # each names a chapter-4 design and the file as its variant
    from thesislib.qd.studies.chapter4_claims import evaluations_to, precomputed_rows, size_after

    class Recorded(list):
        def add(self, claim, thesis, evidence, **kw):
            self.append((claim, kw))

    rows = Recorded()
    nums = precomputed_rows(rows, entries, "ch4.json")
    assert rows and all(kw["design"].startswith("ch4.") and kw["variant"] == "ch4.json" and kw["precomputed"]
                        for _, kw in rows)
    common = min(e["evaluations"] for e in entries)
    assert nums["evaluations"] == common and nums["stop_size"] == st.stop_size
    for e in entries:
        assert size_after(e["log"], common) in nums["sizes"][e["condition"]]
        reached = evaluations_to(e["log"], st.stop_size)
        assert reached in nums["to_stop"][e["condition"]] and reached <= e["evaluations"]
        assert size_after(e["log"], reached - 1) < st.stop_size <= size_after(e["log"], reached)


@pytest.mark.long  # seconds: out of make test-fast
def test_a_resumed_collection_gets_the_plans_stop_size_in_its_checkpoint(tmp_path):
    """A collection checkpointed without a stop size exactly where it first held that many elites is
    finished once a stop-size study resumes it (the checkpoint says so afterwards); one checkpointed past
    that point is refused, since a stop-size run would have ended earlier."""
    st = chapter4_plan("smoke").study("thousand")
    config, loops = study_jobs(st)[0]
    stopped = start_or_resume(tmp_path / "ref", config, loops, build=collection_run, stop_size=st.stop_size)
    at = tmp_path / "at" / "thousand"
    folder = at / study_folder(st, config).split("/", 1)[1]
    # no stop size, stopped by an interrupt where the stop-size run ended (the state an interrupted run leaves)
    cut = start_or_resume(folder, config, stopped.loop, build=collection_run)
    cut.target_loops = loops
    checkpoints.save(cut, folder)
    assert stopped.loop < loops and not checkpoints.resume(folder).finished
    batch = Batch([(config, loops)], at, "smoke", build=collection_run, stop_size=st.stop_size).run()
    again = checkpoints.resume(folder)
    assert batch.done == 1 and again.finished and again.stop_size == st.stop_size and again.loop == stopped.loop
    past = tmp_path / "past" / "thousand"
    start_or_resume(past / study_folder(st, config).split("/", 1)[1], config, loops, build=collection_run)
    batch = Batch([(config, loops)], past, "smoke", build=collection_run, stop_size=st.stop_size).run()
    assert batch.done == 0 and "would have stopped there" in batch.failed[0]
    with pytest.raises(ValueError, match="stop_size must be a positive integer"):
        Batch([], past, "smoke", stop_size=0)


@pytest.mark.long  # seconds: out of make test-fast
def test_one_printed_collection_command_runs_that_collection_and_its_models_only(tmp_path, capsys):
    plan = chapter4_plan("smoke")
    st = plan.study("large")
    assert main(["chapter4", *SMOKE, "--out", str(tmp_path)]) == 0
    line = next(l for l in capsys.readouterr().out.splitlines() if "--collection random/1" in l)
    assert main(shlex.split(line)[3:]) == 0
    made = sorted(p.parent.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("state.json"))
    assert made == ["large/kicker-mixed/mape-iso/seed-1"]
    assert main(["chapter4", *SMOKE, "--collection", "random/1", "--out", str(tmp_path), "--run",
                 "--stage", "models"]) == 0
    models = sorted(p.stem for p in tmp_path.rglob("models/*.json"))
    assert models == sorted(st.models)
    assert main(["chapter4", *SMOKE, "--collection", "random/1", "--out", str(tmp_path)]) == 0
    assert capsys.readouterr().out.strip().splitlines()[-1].endswith("--collection random/1 --run --stage models")


def test_a_collection_copied_from_another_study_is_not_finished_for_this_one(tmp_path):
    """``large``'s finished collection, copied into a ``thousand`` folder before the collections stage has
    run there, is refused by the model stage and by summarise (the plan decides, not the checkpoint)."""
    plan = chapter4_plan("smoke")
    large, thousand = plan.study("large"), plan.study("thousand")
    config, loops = study_jobs(large)[0]
    folder = tmp_path / study_folder(thousand, config)
    short = start_or_resume(folder, config, 1, build=collection_run)  # its own plan: 1 loop, then finished
    assert short.finished and short.archive.size < thousand.stop_size
    from thesislib.qd.studies.chapter4_models import run_model_jobs

    jobs = [j for j in model_jobs(select4(plan, ["thousand"])) if j[0] == study_folder(thousand, config)]
    done, failed = run_model_jobs(jobs, tmp_path)
    assert done == 0 and all("unfinished for study thousand" in line for line in failed)


@pytest.mark.slow
def test_a_stop_size_study_made_in_parts_on_two_machines_equals_it_made_at_once(tmp_path, capsys):
    """``summarise --merge``: two runs folders (two machines or sessions), each with some of the smoke
    ``thousand`` collections, merged into one file in either order, give the collections of the study run in
    one folder and summarised at once (everything but their seconds), with the calls of both folders; until
    the last part, the file lists what is missing and ``read`` refuses it. A collection that differs between
    the file and a part is refused by name; a study compared at its smallest size cannot be made in parts."""
    st = chapter4_plan("smoke").study("thousand")
    base = ["chapter4", "--scale", "smoke", "--study", "thousand", "--run"]
    names = [f"{c.add_condition}/{c.seed}" for c, _ in study_jobs(st)]
    parts = {"a": names[::2], "b": names[1::2]}
    for part, chosen in parts.items():
        assert main([*base, "--out", str(tmp_path / part), *[a for n in chosen for a in ("--collection", n)]]) == 0
    assert main([*base, "--out", str(tmp_path / "whole")]) == 0
    whole = tmp_path / "whole.json"
    assert main(["summarise", "--runs", str(tmp_path / "whole"), "--out", str(whole)]) == 0
    reference = {e["folder"]: ch4_files._results(e) for e in ch4_files.read(whole)[0]}
    for order in (("a", "b"), ("b", "a")):
        out = tmp_path / f"merged-{''.join(order)}.json"
        assert main(["summarise", "--merge", "--runs", str(tmp_path / order[0]), "--out", str(out)]) == 0
        assert "holds 2 of 4 collections; still missing" in capsys.readouterr().out
        with pytest.raises(PrecomputedError, match="made in parts"):
            ch4_files.read(out)
        held, _, missing = ch4_files.read_partial(out)
        assert sorted(e["folder"] for e in held) == sorted(
            ch4_files.read_partial(tmp_path / "whole.json")[0][i]["folder"]
            for i in range(4) if names[i] in parts[order[0]])
        assert sorted(missing) == sorted(set(reference) - {e["folder"] for e in held})
        assert main(["summarise", "--merge", "--runs", str(tmp_path / order[1]), "--out", str(out)]) == 0
        assert "holds 4 of 4 collections: the study is complete" in capsys.readouterr().out
        entries, prov = ch4_files.read(out)
        assert {e["folder"]: ch4_files._results(e) for e in entries} == reference
        assert [e["folder"] for e in entries] == [e["folder"] for e in ch4_files.read(whole)[0]]
        calls = [json.loads((tmp_path / p / "provenance.json").read_text())["calls"] for p in order]
        assert prov["calls"] == sorted(calls[0] + calls[1], key=lambda c: c["started"])
        # merging a part again adds nothing
        assert main(["summarise", "--merge", "--runs", str(tmp_path / order[1]), "--out", str(out)]) == 0
        assert ch4_files.read(out)[1]["calls"] == prov["calls"]
    # a collection that differs from the file's own is refused, by name and field
    data = json.loads(out.read_text())
    data["collections"][0]["sigma"] += 1e-9
    out.write_text(json.dumps(data))
    assert main(["summarise", "--merge", "--runs", str(tmp_path / "a"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"collection {data['collections'][0]['folder']} differs" in err and "sigma" in err
    # a damaged checkpoint is an error naming it, not a missing collection
    state = next((tmp_path / "a").rglob("state.json"))
    saved = state.read_text()
    state.write_text("{not json")
    assert main(["summarise", "--merge", "--runs", str(tmp_path / "a"), "--out", str(tmp_path / "d.json")]) == 2
    assert "damaged" in capsys.readouterr().err and not (tmp_path / "d.json").exists()
    state.write_text(saved)
    # parts that ran other numeric settings are not merged
    data = json.loads(out.read_text())
    data["collections"][0]["sigma"] -= 1e-9
    for call in data["provenance"]["calls"]:
        call["machine"]["versions"]["torch"] = "0.0"
    out.write_text(json.dumps(data))
    assert main(["summarise", "--merge", "--runs", str(tmp_path / "a"), "--out", str(out)]) == 2
    assert "other numeric settings" in capsys.readouterr().err
    # a part of another plan (the smoke thousand at another budget factor) is not merged either
    assert main([*base, "--budget-factor", "2", "--collection", names[0], "--out", str(tmp_path / "x2")]) == 0
    assert main(["summarise", "--merge", "--runs", str(tmp_path / "x2"), "--out", str(whole)]) == 2
    assert "holds another plan" in capsys.readouterr().err
    # a part with no finished collection (its collection not yet run through the model stage) adds nothing
    only = tmp_path / "only"
    assert main([*base, "--stage", "collections", "--collection", names[0], "--out", str(only)]) == 0
    assert main(["summarise", "--merge", "--runs", str(only), "--out", str(tmp_path / "o.json")]) == 2
    assert "no finished collection" in capsys.readouterr().err
    # a study whose diagnostics compare its collections at their smallest size is summarised at once
    assert main(["chapter4", *SMOKE, "--collection", "random/1", "--out", str(tmp_path / "l"), "--run"]) == 0
    assert main(["summarise", "--merge", "--runs", str(tmp_path / "l"), "--out", str(tmp_path / "l.json")]) == 2
    assert "only a study run to a stop size" in capsys.readouterr().err
