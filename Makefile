# The two commands of the README:
#   make book   build the HTML book (default scale: book) into _build/<scale>/_build/html
#               (_build/<scale>-runs/ when THESISLIB_RUNS points chapter 5 at a runs folder)
#   make test   run the whole test suite (unit, notebooks at smoke scale, book build + browser)
#   (make test-fast: the lint and only the tests that take seconds, for the edit-run loop)
# Each creates or updates .venv from environment.txt first, so nothing else is needed.

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
SCALE  ?= $(if $(THESISLIB_SCALE),$(THESISLIB_SCALE),book)
# THESISLIB_RUNS (a runs folder for chapter 5) gets its own build and cache folder: the
# execution cache only sees code cells, so it would otherwise mix computed and loaded results.
OUT    := _build/$(SCALE)$(if $(strip $(THESISLIB_RUNS)),-runs,)
# The numeric libraries' CPU dispatch, pinned in every process the book and the tests start, notebook
# kernels included, so every machine computes the same bits (thesislib.dispatch; stdlib only).
PINS   := $(shell $(PYTHON) -c "from thesislib import dispatch; dispatch.main([])")

.PHONY: book test test-fast lint check-scale venv browser lab clean clean-cache

book: check-scale $(STAMP)
	env $(PINS) THESISLIB_SCALE=$(SCALE) $(VENV)/bin/jupyter-book build . --path-output $(OUT) -W --keep-going
	@echo "The book is at $(OUT)/_build/html/index.html"

test: $(STAMP) browser lint
	env $(PINS) THESISLIB_SCALE=smoke $(PY) -m pytest

# The tests that take seconds (no notebooks, book, CPU-dispatch cases, fault runs or regression digests).
test-fast: $(STAMP) lint
	env $(PINS) THESISLIB_SCALE=smoke $(PY) -m pytest -m "not slow and not long" -q

# pyflakes, import order and lines of at most 120 characters (pyproject.toml's [tool.ruff])
lint: $(STAMP)
	$(VENV)/bin/ruff check thesislib tests benchmarks book/_ext

# Fails in a second, before anything is installed, on an unknown scale.
check-scale:
	@THESISLIB_SCALE=$(SCALE) $(PYTHON) -m thesislib.scale >/dev/null

venv: $(STAMP)

$(STAMP): environment.txt pyproject.toml thesislib/envs/_box2d_episodes.cpp thesislib/envs/build_compiled.py
	@$(PYTHON) -c 'import sys; v = sys.version_info[:2]; sys.exit(0 if v == (3, 11) else "thesislib needs Python 3.11 (pybullet has wheels only for 3.11); found %d.%d at $(PYTHON). Set PYTHON=/path/to/python3.11" % v)'
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r environment.txt
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	@# the compiled Box2D engine (C++; one line and the lean engine instead if it cannot be built)
	$(PY) -m thesislib.envs.build_compiled
	touch $@

# The browser test drives Debian's chromium through playwright (no browser download).
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "installing Debian's chromium for the browser test"; \
	  apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium; }

# Open the chapters interactively (jupytext lets JupyterLab open the MyST notebooks).
lab: $(STAMP)
	env $(PINS) $(VENV)/bin/jupyter lab notebooks/

# Forget executed notebooks (and Sphinx's parsed pages, else unchanged pages are not re-read).
clean-cache:
	rm -rf $(OUT)/_build/.jupyter_cache $(OUT)/_build/.doctrees

clean:
	rm -rf _build
