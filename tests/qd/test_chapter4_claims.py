"""Chapter 4's claims rows against their designs (thesislib/claims/designs/ch4.py): the seeds each scale
and each committed study runs, the rows every source adds, and the two rows reframed as the thesis words
them (AE-CNN's "almost 50 orders of magnitude, on all of the considered datasets"; the VAE's "highly
divergent mapping, when using any of the considered datasets")."""

from __future__ import annotations

import numpy as np
import pytest

from thesislib.claims import ClaimsTable, designs
from thesislib.claims.designs import ch4 as ch4_designs
from thesislib.paths import REPO_ROOT
from thesislib.qd import ADD_CONDITIONS
from thesislib.qd.studies import chapter4_files as ch4_files
from thesislib.qd.studies.chapter4 import CH4_MODELS, CH4_STUDIED, collection_budget
from thesislib.qd.studies.chapter4_claims import (
    THESIS_EVALUATIONS,
    correlation_rows,
    precomputed_rows,
    size_rows,
    training_rows,
    tz_rows,
)

FILES = ("large.json", "thousand.json")
#: the designs of one source's rows, in the order they are added (the anchors are positional)
ORDER = ("sizes-neighbour-different", "sizes-timing-last", "sizes-random", "sizes-few-thousand",
         "sigma-neighbour-similar", "sigma-neighbour-different", "tz-cnn", "tz-vae", "tz-lipschitz-vae",
         "tz-lipschitz-fc", "tz-fc-contractive", "tz-fc-well-behaved", "training-random")


def _committed(name):
    entries, _, missing = ch4_files.read_partial(REPO_ROOT / "book" / "precomputed" / "chapter4" / name)
    assert not missing
    return entries


@pytest.fixture(scope="module")
def committed_rows():
    table = ClaimsTable("ch4_test", scale="book")
    for name in FILES:
        precomputed_rows(table, _committed(name), name)
    return table.claims


def test_every_ch4_design_is_declared_once_with_the_thesis_direction():
    keys = [d.key for d in ch4_designs.DESIGNS]
    assert keys == [f"ch4.{k}" for k in ORDER]
    for d in ch4_designs.DESIGNS:
        assert designs.get(d.key) is d
        assert d.expect in (">", "<"), f"{d.key}: a comparison needs the thesis' direction"
        assert set(d.variants) == {"build", *FILES}
        assert d.test in ("unpaired", "paired", "constant")


@pytest.mark.parametrize("scale", ["smoke", "book", "full"])
def test_the_build_variant_declares_the_seeds_the_scale_runs(scale):
    seeds = collection_budget(scale).seeds
    assert designs.get("ch4.sizes-random").n(scale, "build") == seeds
    assert designs.get("ch4.sigma-neighbour-similar").n(scale, "build") == seeds
    # the notebook trains its autoencoders on seed 0's collections: one per dataset, three pooled
    assert designs.get("ch4.tz-cnn").n(scale, "build") == 1
    assert designs.get("ch4.tz-lipschitz-vae").n(scale, "build") == len(CH4_STUDIED)
    # its rows, on numbers of the build's shapes, are the declared ones (the table checks each against its design)
    rng = np.random.default_rng(0)
    b = collection_budget(scale)
    table = ClaimsTable("ch4_test", scale=scale, budget=(b.evaluations, THESIS_EVALUATIONS, "evaluations"))
    size_rows(table, {c: list(rng.integers(10, 99, seeds)) for c in ADD_CONDITIONS}, b.evaluations, variant="build")
    correlation_rows(table, {c: list(rng.uniform(0.1, 0.5, seeds)) for c in ADD_CONDITIONS}, 10, variant="build")
    tz_rows(table, {m: {c: [float(10 ** rng.uniform(-3, 3))] for c in CH4_STUDIED} for m in CH4_MODELS}, "synthetic",
            variant="build")
    training_rows(table, {c: [float(rng.uniform(0.05, 0.2))] for c in CH4_STUDIED}, variant="build")
    assert [c.design for c in table.claims] == [f"ch4.{k}[build]" for k in ORDER]
    few = table.claims[ORDER.index("sizes-few-thousand")]
    # a number the thesis reached at 2e6 evaluations: judged only at the full scale, which runs them
    assert (few.verdict == "not at this scale") == (scale != "full") and "7 conditions" in few.seeds
    cnn = table.claims[ORDER.index("tz-cnn")]
    assert cnn.verdict == "undecidable" and cnn.p_min == pytest.approx(0.5)


def test_a_row_without_its_source_is_refused():
    table = ClaimsTable("ch4_test", scale="book")
    with pytest.raises(TypeError, match="variant"):
        training_rows(table, {c: [0.1] for c in CH4_STUDIED})
    with pytest.raises(ValueError, match="variant 'other.json' is not declared"):
        training_rows(table, {c: [0.1, 0.2, 0.3] for c in CH4_STUDIED}, variant="other.json")


def test_the_committed_files_hold_the_declared_seeds():
    for name in FILES:
        entries = _committed(name)
        per = {c: sum(e["condition"] == c for e in entries) for c in ADD_CONDITIONS}
        assert set(per.values()) == {designs.get("ch4.sizes-random").n("book", name)}
        studied = [e for e in entries if e["models"]]
        assert sorted({e["condition"] for e in studied}) == sorted(CH4_STUDIED)
        assert len(studied) == designs.get("ch4.tz-lipschitz-vae").n("book", name)


def test_the_committed_studies_add_every_row_in_order(committed_rows):
    assert len(committed_rows) == 2 * len(ORDER)
    expected = [f"ch4.{k}[{name}]" for name in FILES for k in ORDER]
    assert [c.design for c in committed_rows] == expected
    assert [c.anchor for c in committed_rows] == [f"claim-ch4-{i}" for i in range(1, 2 * len(ORDER) + 1)]
    assert all(c.precomputed for c in committed_rows)


def test_the_cnn_row_tests_almost_50_orders_on_every_dataset(committed_rows):
    for name in FILES:
        row = committed_rows[FILES.index(name) * len(ORDER) + ORDER.index("tz-cnn")]
        assert "almost 50 orders of magnitude" in row.claim and "at least 40 orders" in row.claim
        assert "on all of the considered datasets" in row.thesis
        # per dataset, three collections each against 40 orders: the design cannot reach 0.05
        assert row.seeds == "3 collections" and row.p_min == pytest.approx(1 / 8)
        assert row.verdict == "undecidable" and "Holm's adjustment over 3" in row.rule
        orders = row.measured.split("median per dataset): ")[1].split(";")[0]
        values = dict(part.rsplit(" ", 1) for part in orders.split(", "))
        assert set(values) == set(CH4_STUDIED)
        assert all(float(v) < 0 for v in values.values())  # AE-CNN's T is below AE-FC's in these studies


def test_the_vae_row_tests_a_highly_divergent_decoder_against_a_constant(committed_rows):
    for name in FILES:
        row = committed_rows[FILES.index(name) * len(ORDER) + ORDER.index("tz-vae")]
        assert "highly divergent" in row.claim and "AE-FC" not in row.claim
        assert "any of the considered datasets" in row.thesis
        assert row.verdict == "undecidable" and row.p_min == pytest.approx(1 / 8)
        assert "vs the threshold 4.0" in row.measured


def test_the_other_committed_verdicts(committed_rows):
    verdicts = {(c.design.split("[")[0], c.design.split("[")[1][:-1]): c.verdict for c in committed_rows}
    for name in FILES:
        assert verdicts[("ch4.sizes-few-thousand", name)] == "not at this scale"
        assert verdicts[("ch4.tz-lipschitz-vae", name)] == "holds"
        assert verdicts[("ch4.tz-lipschitz-fc", name)] == "contradicted"
        assert verdicts[("ch4.tz-fc-contractive", name)] == "undecidable"
        assert verdicts[("ch4.tz-fc-well-behaved", name)] == "holds"
        for k in ("sizes-neighbour-different", "sizes-timing-last", "sizes-random", "sigma-neighbour-similar",
                  "sigma-neighbour-different", "training-random"):
            assert verdicts[(f"ch4.{k}", name)] == "inconclusive"  # 3 + 3 seeds can decide, these did not
