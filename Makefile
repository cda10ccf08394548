# Everything the README's two commands need, from a fresh clone, at the lock's versions.
SHELL  := bash
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
SWEEP_STAMP := $(VENV)/.installed-sweep
LOCK       := requirements/dev.lock
SWEEP_LOCK := requirements/sweep.lock
LATEST     ?= .venv-latest
# what install puts in the venv beside the lock: this checkout, editable (a wheel's path also works)
PROJECT    ?= -e .
export MUJOCO_GL ?= egl

# The CPU build of torch, installed before the rest: the lock's version (2.13.0+cpu) is not on
# PyPI, whose build of it pulls several GB of CUDA libraries. pip takes it from the machine's
# wheel folder where one is configured, else from PyTorch's CPU index.
TORCH       := $(shell sed -n 's/^\(torch==[^ ]*\).*/\1/p' $(LOCK))
TORCH_INDEX ?= https://download.pytorch.org/whl/cpu
# At lock time uv (which reads no pip configuration) looks for that build in the same places.
FIND_LINKS  := $(shell $(PYTHON) -m pip config get global.find-links 2>/dev/null)
LOCK_TORCH  := $(if $(FIND_LINKS),--find-links $(FIND_LINKS),--extra-index-url $(TORCH_INDEX) --index-strategy unsafe-best-match)
LOCK_FLAGS  := --python-version 3.11 --python-platform x86_64-manylinux_2_28 --generate-hashes \
	--custom-compile-command "make lock" $(LOCK_TORCH)

# Installs exactly the lock (hash-checked, no resolution), then the project itself without
# its dependencies or an isolated build (whose setuptools would be resolved afresh).
define install_torch
	$(1)/pip install -q --no-deps $(TORCH) 2>/dev/null || \
		$(1)/pip install -q --no-deps $(TORCH) --extra-index-url $(TORCH_INDEX)
endef
define install_lock
	$(call install_torch,$(1))
	$(1)/pip install -q --require-hashes --no-deps -r $(2)
	$(1)/pip install -q --no-deps --no-build-isolation $(PROJECT)
endef

.PHONY: install demo test test-slow test-latest mutation lint typecheck lock clean

$(STAMP): pyproject.toml $(LOCK)
	@if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null && ! ldconfig -p | grep -q libEGL.so.1; then \
		echo "installing headless rendering libraries (libegl1, libegl-mesa0, libgl1)"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libegl1 libegl-mesa0 libgl1 >/dev/null; \
	fi
	$(PYTHON) -m venv $(VENV)
	$(call install_lock,$(BIN),$(LOCK))
	rm -f $(SWEEP_STAMP)
	touch $(STAMP)

install: $(STAMP)

# the slow tier also runs the Ray Tune sweep end to end: ray[tune] (~0.5 GB) only for it
$(SWEEP_STAMP): $(STAMP) $(SWEEP_LOCK)
	$(BIN)/pip install -q --require-hashes --no-deps -r $(SWEEP_LOCK)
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
	$(BIN)/pytest -m slow --durations=15

# Recompiles the locks from pyproject.toml's ranges and requirements/lock.in: the newest
# versions they allow, for CPython 3.11 on x86-64 Linux. sweep.lock is held to dev.lock's
# versions, so that adding Ray to the venv changes nothing else.
lock: install
	$(BIN)/uv pip compile -q pyproject.toml requirements/lock.in --extra dev $(LOCK_FLAGS) -o $(LOCK)
	$(BIN)/uv pip compile -q pyproject.toml requirements/lock.in --extra dev --extra sweep \
		-c $(LOCK) $(LOCK_FLAGS) -o $(SWEEP_LOCK)

# The newest versions the ranges allow (the machine's one CPU torch aside), in a venv of their
# own: lint, type check and the fast tests. What differs from the lock is printed first, and
# what the ranges keep out (a newer release beyond an upper bound) after.
test-latest:
	rm -rf $(LATEST)
	$(PYTHON) -m venv $(LATEST)
	$(LATEST)/bin/pip install -q --upgrade pip
	$(call install_torch,$(LATEST)/bin)
	$(LATEST)/bin/pip install -q -e '.[dev]'
	@echo "--- the lock (<) against the newest the ranges allow (>):"
	@diff <(grep -E '^[a-z0-9]' $(LOCK) | cut -d' ' -f1 | tr 'A-Z_' 'a-z-' | sort) \
		<($(LATEST)/bin/pip freeze --all --exclude-editable | tr 'A-Z_' 'a-z-' | sort) || true
	@echo "--- newer releases that the ranges keep out:"
	@$(LATEST)/bin/pip list --outdated --exclude-editable 2>/dev/null || true
	$(LATEST)/bin/ruff check .
	$(LATEST)/bin/ruff format --check .
	$(LATEST)/bin/mypy
	BIPED_UNLOCKED=1 $(LATEST)/bin/pytest -p no:cacheprovider

# Mutation testing of the functions tests/mutation_score.py's SCOPE names (in the modules
# [tool.mutmut] lists in pyproject.toml), each mutant judged by the fast tests that reach it:
# an hour or more on 2 cores, so not in CI; run it before you stop when you touched those
# modules (CONTRIBUTING.md). mutmut re-runs every mutant it is given, so each run is whole;
# SAMPLE=37 runs the mutants whose numbers end in 3 or 7 (a systematic fifth). Prints every
# survivor's diff, then the score per module.
SAMPLE ?=
MUTATION_SAMPLE := $(if $(SAMPLE),--sample $(SAMPLE))
mutation: install
	eval $(BIN)/mutmut run --max-children 2 \
		$$($(BIN)/python tests/mutation_score.py --patterns $(MUTATION_SAMPLE))
	@$(BIN)/mutmut results | sed -n 's/^ *\([^ :]*\): \(survived\|no tests\|suspicious\)$$/\1/p' | \
		while read -r mutant; do $(BIN)/mutmut show "$$mutant"; done
	@$(BIN)/mutmut results --all true | $(BIN)/python tests/mutation_score.py $(MUTATION_SAMPLE)

clean:
	rm -rf $(VENV) $(LATEST) mutants .pytest_cache .mypy_cache .ruff_cache

# Re-runs the README's cheapest tables with their commands on today's configs (the corrector
# table's flat and push_hard rows, the INS bench per profile: ~3 min on 2 cores) and fails on
# a printed figure that no longer reproduces (tests/test_readme_tables.py).
.PHONY: results-check
results-check: install
	$(BIN)/pytest -m slow tests/test_readme_tables.py
