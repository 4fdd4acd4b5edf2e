"""A fit interrupted between two epochs goes on from its saved state and ends where an uninterrupted
fit ends, bit for bit (thesislib.manifold.fit_checkpoint; issue 41)."""

import numpy as np
import pytest
import torch

import thesislib  # noqa: F401  (the numeric pins before numpy's first use)
from thesislib.manifold import AEFC, VAE, FitCheckpoint, TrainConfig, train, xavier_init
from thesislib.seeding import torch_generator

CONFIG = TrainConfig(lr=1e-3, max_epochs=16, min_epochs=12, window=4, seed=5)


class Interrupted(Exception):
    pass


def _model(kind=AEFC):
    return xavier_init(kind(30, 3, hidden=16), torch_generator(0, "test-fit"))


def _data(seed=0, n=100):
    return np.random.default_rng(seed).normal(size=(n, 30)).astype(np.float32)


def _weights(model):
    return {k: v.clone() for k, v in model.state_dict().items()}


def _same(a, b) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def _interrupt_after(monkeypatch, saves: int):
    """Make the ``saves``-th save of any FitCheckpoint the last thing a fit does (as a kill right after it)."""
    original, count = FitCheckpoint.save, [0]

    def save(self, state):
        original(self, state)
        count[0] += 1
        if count[0] == saves:
            raise Interrupted(f"stopped after epoch {state['epoch']}")

    monkeypatch.setattr(FitCheckpoint, "save", save)
    return count


@pytest.mark.parametrize("kind", [AEFC, VAE], ids=["ae-fc", "vae"])
def test_an_interrupted_fit_resumes_to_the_same_bits(tmp_path, monkeypatch, kind):
    X = _data()
    straight = _model(kind)
    start = _weights(straight)
    hist = train(straight, X, CONFIG)
    with_saves = _model(kind)
    train(with_saves, X, CONFIG, checkpoint=FitCheckpoint(tmp_path / "other", every_seconds=0))
    assert _same(_weights(with_saves), _weights(straight))  # saving changes nothing
    assert not (tmp_path / "other" / "fit.pt").exists()  # and the file goes when the fit ends

    _interrupt_after(monkeypatch, 7)
    first = _model(kind)
    with pytest.raises(Interrupted, match="after epoch 7"):
        train(first, X, CONFIG, checkpoint=FitCheckpoint(tmp_path, every_seconds=0))
    assert (tmp_path / "fit.pt").exists()
    monkeypatch.undo()
    again = _model(kind)  # the run starts the fit again from the same weights (its last loop's checkpoint)
    assert _same(_weights(again), start)
    resumed = train(again, X, CONFIG, checkpoint=FitCheckpoint(tmp_path, every_seconds=0))
    assert _same(_weights(again), _weights(straight))
    assert resumed.train == hist.train and resumed.test == hist.test and resumed.epochs == hist.epochs
    assert resumed.stopped_early == hist.stopped_early
    assert not (tmp_path / "fit.pt").exists()


def test_a_saved_state_of_another_fit_is_not_used(tmp_path, monkeypatch):
    """Other data, another configuration or other starting weights: another fit, which starts from
    its first epoch (and replaces the file)."""
    _interrupt_after(monkeypatch, 3)
    with pytest.raises(Interrupted):
        train(_model(), _data(0), CONFIG, checkpoint=FitCheckpoint(tmp_path, every_seconds=0))
    monkeypatch.undo()
    for X, config in ((_data(1), CONFIG), (_data(0), TrainConfig(**{**vars(CONFIG), "seed": 6}))):
        reference = _model()
        train(reference, X, config)
        model = _model()
        train(model, X, config, checkpoint=FitCheckpoint(tmp_path, every_seconds=3600))
        assert _same(_weights(model), _weights(reference))
    key = FitCheckpoint.key(_model(), _data(0), CONFIG)
    other_start = _model()
    with torch.no_grad():
        next(other_start.parameters())[0, 0] += 1.0
    assert FitCheckpoint.key(other_start, _data(0), CONFIG) != key


def test_a_damaged_fit_file_is_named_and_the_fit_starts_over(tmp_path):
    (tmp_path / "fit.pt").write_bytes(b"not a torch file")
    reference = _model()
    train(reference, _data(), CONFIG)
    model = _model()
    with pytest.warns(RuntimeWarning, match=r"fit\.pt cannot be read .*the fit starts from its first epoch"):
        train(model, _data(), CONFIG, checkpoint=FitCheckpoint(tmp_path, every_seconds=3600))
    assert _same(_weights(model), _weights(reference))
    with pytest.raises(ValueError, match="every_seconds must be a non-negative number"):
        FitCheckpoint(tmp_path, every_seconds=-1)


def test_a_save_is_due_after_its_interval(tmp_path, monkeypatch):
    clock = [100.0]
    monkeypatch.setattr("thesislib.manifold.fit_checkpoint.time.monotonic", lambda: clock[0])
    cp = FitCheckpoint(tmp_path, every_seconds=600)
    cp.start()
    clock[0] += 599
    assert not cp.due()
    clock[0] += 1
    assert cp.due()
