# Everything the README's two commands need, from a fresh clone.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
SWEEP_STAMP := $(VENV)/.installed-sweep
export MUJOCO_GL ?= egl

.PHONY: install demo test test-slow lint typecheck clean

# torch first, pinned to the CPU build on disk: an unpinned torch pulls a multi-GB CUDA build.
$(STAMP): pyproject.toml
	@if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null && ! ldconfig -p | grep -q libEGL.so.1; then \
		echo "installing headless rendering libraries (libegl1, libegl-mesa0, libgl1)"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libegl1 libegl-mesa0 libgl1 >/dev/null; \
	fi
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

# the slow tier also runs the Ray Tune sweep end to end: ray[tune] (~0.5 GB) only for it
$(SWEEP_STAMP): $(STAMP)
	$(BIN)/pip install -q -e '.[dev,sweep]'
	touch $(SWEEP_STAMP)

demo: install
	$(BIN)/biped demo

lint: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: install
	$(BIN)/mypy

test: lint typecheck
	$(BIN)/pytest

test-slow: $(SWEEP_STAMP)
	$(BIN)/pytest -m slow

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
