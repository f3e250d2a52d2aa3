# Two entry points on a fresh machine:  `make demo`  and  `make test`.
# `make demo` installs the package alone; `make test` adds the extras the tests need: `dev` (test
# and lint tools), `robots` (example-robot-data, the Panda's URDF, about 440 MB) so that CI tests
# the Panda too, and `rl` (Gymnasium, for the environment in wiping.envs). Both install with the
# versions of constraints.txt (the ones the figures were measured with). Both reinstall (so rebuild
# the C extension of wiping/cell/_physics_loop.c) when it or setup.py changes. `make test` also
# builds the documentation site (the extra `docs`) with --strict, so a broken link or reference
# fails it; `make docs` builds it alone into site/. `make results` runs every bundled scenario on
# both KUKA arms with the defaults into docs/results/metrics/ (and with the sphere and the flat
# pad's rectangle into docs/results/metrics_sphere/ and metrics_flat_rectangle/) and renders
# docs/results.md and the README's tables from them; `make results-render` only renders
# (tests/test_results.py checks it is current).
# It also runs `make wheel-check` (tools/wheel_check.sh): the sdist, the wheel built from it, installed
# in a fresh venv outside the checkout, the command and a Panda-free subset of the tests against it.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test
TEST_EXTRAS ?= dev,robots,rl,docs
DOCS_STAMP := $(VENV)/.installed-docs
export MUJOCO_GL ?= egl
export NO_MKDOCS_2_WARNING ?= 1

.PHONY: demo test lint typecheck wheel-check docs results results-render bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(STAMP): pyproject.toml constraints.txt setup.py wiping/cell/_physics_loop.c | $(BIN)/python
	$(BIN)/python -m pip install -q -c constraints.txt -e .
	touch $(STAMP)

$(TEST_STAMP): pyproject.toml constraints.txt setup.py wiping/cell/_physics_loop.c | $(BIN)/python
	$(BIN)/python -m pip install -q -c constraints.txt -e '.[$(TEST_EXTRAS)]'
	touch $(STAMP) $(TEST_STAMP)

$(DOCS_STAMP): pyproject.toml constraints.txt setup.py wiping/cell/_physics_loop.c | $(BIN)/python
	$(BIN)/python -m pip install -q -c constraints.txt -e '.[docs]'
	touch $(STAMP) $(DOCS_STAMP)

demo: $(STAMP)
	$(BIN)/wiping run flat_acquire --out out/flat_acquire

lint: $(TEST_STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: $(TEST_STAMP)
	$(BIN)/mypy

docs: $(DOCS_STAMP)
	$(BIN)/mkdocs build --strict --site-dir site

results: $(STAMP)
	$(BIN)/python tools/results.py run
	$(BIN)/python tools/results.py run --pad sphere
	$(BIN)/python tools/results.py run --pad rectangle
	$(BIN)/python tools/results.py render

results-render: $(STAMP)
	$(BIN)/python tools/results.py render

wheel-check: $(TEST_STAMP)
	bash tools/wheel_check.sh $(BIN)/python

test: lint typecheck wheel-check
	$(BIN)/mkdocs build --strict --site-dir site
	$(BIN)/python -m pytest -q tests

bench: $(TEST_STAMP)
	$(BIN)/wiping bench

clean:
	rm -rf $(VENV) out site build dist .pytest_cache .mypy_cache .ruff_cache
