# Two entry points on a fresh machine:  `make demo`  and  `make test`.
# `make test` installs the optional extra `robots` (example-robot-data, the Panda's URDF) so that
# CI tests the Panda too.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
export MUJOCO_GL ?= egl

.PHONY: demo test lint typecheck bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[dev,robots]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/wiping run flat_acquire --out out/flat_acquire

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: $(STAMP)
	$(BIN)/mypy

test: lint typecheck
	$(BIN)/python -m pytest -q tests

bench: $(STAMP)
	$(BIN)/wiping bench

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache
