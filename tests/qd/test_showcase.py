"""The elites chosen for pictures (thesislib.qd.core.showcase) and the archive maps of chapter 5."""

import numpy as np
import pytest

import thesislib  # noqa: F401  (the numeric pins before numpy's first use)
from thesislib.envs.descriptors import GridDescriptor
from thesislib.qd.core.archive import GridArchive
from thesislib.qd.core.showcase import showcase, spread_elites
from thesislib.qd.studies.chapter5_report import archive_map, archives_text


def test_spread_elites_starts_at_the_fittest_and_then_takes_the_farthest():
    coords = np.array([[0.0, 0.0], [0.1, 0.0], [1.0, 1.0], [0.5, 0.5], [0.0, 1.0]])
    fitness = np.array([1.0, 5.0, 0.0, 2.0, -1.0])
    picked = spread_elites(coords, fitness, 3)
    assert picked[0] == 1  # the fittest
    assert picked[1] == 2  # farthest from (0.1, 0)
    assert picked[2] == 4  # then farthest from both: (0, 1) at distance 1 from each
    assert len(set(spread_elites(coords, fitness, 10).tolist())) == 5  # never more than the archive holds
    assert spread_elites(coords, np.array([np.nan, 1.0, 0, 0, 0]), 1)[0] == 1  # a NaN fitness is never first


def test_spread_elites_rejects_bad_input_by_name():
    with pytest.raises(ValueError, match="k must be"):
        spread_elites(np.zeros((2, 2)), np.zeros(2), -1)
    with pytest.raises(ValueError, match="coords must be"):
        spread_elites(np.zeros(3), np.zeros(3), 1)


def test_showcase_copies_the_chosen_elites_of_an_archive():
    grid = GridDescriptor(names=("a", "b"), lows=(0.0, 0.0), highs=(1.0, 1.0), bins=(10, 10))
    archive = GridArchive(grid, n_params=3)
    rng = np.random.default_rng(0)
    values = rng.uniform(0, 1, (40, 2))
    cells = np.array([grid.index(v) for v in values])
    archive.add(rng.normal(size=(40, 3)), cells, values, rng.normal(size=40))
    shown = showcase(archive, 4)
    assert shown["params"].shape == (4, 3) and shown["cells"].shape == (4,)
    assert shown["fitness"][0] == archive.fitness.max()
    for p, c in zip(shown["params"], shown["cells"]):
        assert np.array_equal(archive.params[archive.elite_at(int(c))], p)
    shown["params"][:] = 0  # a copy: the archive keeps its parameters
    assert np.abs(archive.params).sum() > 0


def test_archive_map_is_in_the_descriptors_units():
    grid2 = GridDescriptor(names=("height", "x"), lows=(4.0, 10.0), highs=(7.0, 30.0), bins=(3, 4))
    img, extent, what = archive_map(grid2, np.array([0, 5]), np.array([1.5, 2.5]))
    assert extent == [10.0, 30.0, 4.0, 7.0] and what == "fitness"
    assert img.shape == (3, 4) and img[0, 0] == 1.5 and img[1, 1] == 2.5 and np.isnan(img).sum() == 10
    grid3 = GridDescriptor(names=("code", "y", "x"), lows=(None, -1.0, -2.0), highs=(None, 1.0, 2.0), bins=(3, 2, 2))
    cells = np.ravel_multi_index(([0, 1, 2, 0], [0, 0, 0, 1], [1, 1, 1, 0]), grid3.shape)
    img, extent, what = archive_map(grid3, cells, np.zeros(4))
    assert extent == [-2.0, 2.0, -1.0, 1.0] and what == "cells filled over code"
    assert img[0, 1] == 3 and img[1, 0] == 1 and np.isnan(img[0, 0])


def test_archives_text_names_the_method_that_reaches_furthest():
    grid = GridDescriptor(names=("height", "x"), lows=(4.0, 10.0), highs=(7.0, 30.0), bins=(3, 4))
    shown = {("kicker", "poms"): {"cells": np.array([0]), "values": np.array([[4.5, 28.0]])},
             ("kicker", "mape-iso"): {"cells": np.array([0, 1]), "values": np.array([[6.5, 12.0], [4.1, 11.0]])}}
    text = archives_text(shown, {"kicker": grid})
    assert "PoMS reaches furthest in x" in text and "MAPE-Iso in height" in text and "2 cells" in text


def test_episode_frames_spread_over_the_episode_and_show_a_given_view():
    from thesislib.envs.registry import env_info
    from thesislib.evaluation.pictures import episode_frames

    params = np.random.default_rng(5).uniform(-1, 1, env_info("kicker").policy.n_params)
    frames, ev = episode_frames("kicker", params, n_frames=3, width=80, height=40)
    assert ev.length >= 2 and len(frames) == 3 and all(f.shape == (40, 80, 3) for f in frames)
    wide, _ = episode_frames("kicker", params, n_frames=3, width=80, height=40, view=((30.0, 70.0), (0.0, 10.0)))
    assert not np.array_equal(wide[0], frames[0])  # another part of the world
    with pytest.raises(ValueError, match="n_frames"):
        episode_frames("kicker", params, n_frames=1)
