import subprocess
import sys
import time

import pytest

from thesislib import scale


def test_default_is_book(monkeypatch):
    monkeypatch.delenv("THESISLIB_SCALE", raising=False)
    assert scale.current() == "book"
    monkeypatch.setenv("THESISLIB_SCALE", "  ")
    assert scale.current() == "book"


@pytest.mark.parametrize("raw, expected", [("smoke", "smoke"), ("BOOK", "book"), (" full ", "full")])
def test_valid_scales_are_normalised(monkeypatch, raw, expected):
    monkeypatch.setenv("THESISLIB_SCALE", raw)
    assert scale.current() == expected


def test_unknown_scale_names_the_variable_and_the_allowed_values(monkeypatch):
    monkeypatch.setenv("THESISLIB_SCALE", "bogus")
    with pytest.raises(scale.ScaleError) as err:
        scale.current()
    assert "THESISLIB_SCALE='bogus'" in str(err.value)
    assert "smoke, book, full" in str(err.value)


def test_pick_returns_the_value_of_the_scale():
    assert scale.pick(smoke=1, book=2, full=3, scale="smoke") == 1
    assert scale.pick(smoke=1, book=2, full=3, scale="full") == 3
    with pytest.raises(scale.ScaleError):
        scale.pick(smoke=1, book=2, full=3, scale="huge")


def test_module_entry_point_exits_2_with_a_message():
    proc = subprocess.run(
        [sys.executable, "-m", "thesislib.scale"],
        env={"THESISLIB_SCALE": "bogus", "PATH": ""},
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "allowed values: smoke, book, full" in proc.stderr


def test_make_book_fails_fast_on_an_unknown_scale(repo):
    start = time.perf_counter()
    proc = subprocess.run(
        ["make", "--no-print-directory", "book", "THESISLIB_SCALE=bogus"],
        cwd=repo,
        capture_output=True,
        text=True,
        timeout=120,
    )
    elapsed = time.perf_counter() - start
    assert proc.returncode != 0
    assert "allowed values: smoke, book, full" in proc.stderr
    assert elapsed < 30, f"make book took {elapsed:.1f} s to reject the scale"
