# Two commands set everything up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3.11
# The second interpreter CI runs the suite on (ROS 2 Jazzy's Python): pyenv's 3.12 if it has
# one (its shim fails unless 3.12 is selected), else python3.12 from PATH.
PYTHON312 ?= $(firstword $(wildcard $(HOME)/.pyenv/versions/3.12*/bin/python3.12) python3.12)
VENV := .venv
VENV312 := .venv312
STAMP_312 := $(VENV312)/.installed-all
BIN := $(VENV)/bin
STAMP_BASE := $(VENV)/.installed-base
STAMP_ALL := $(VENV)/.installed-all
CHROMIUM := /usr/bin/chromium

.PHONY: demo test test-py312 lint typecheck pytest bench clean help

help:
	@echo "make demo   - create .venv, install, run a simulated teaching session (writes ./demo-output)"
	@echo "make test   - install everything (ROS 2 wheels, Chromium) and run ruff, mypy and pytest"
	@echo "make test-py312 - the same pytest suite on Python 3.12 (own venv $(VENV312))"
	@echo "make bench  - run the benchmarks in benchmarks/"

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip setuptools wheel

$(STAMP_BASE): pyproject.toml | $(BIN)/python
	$(BIN)/pip install -e .
	$(BIN)/vborders warm-up
	touch $@

$(STAMP_ALL): pyproject.toml | $(BIN)/python
	$(BIN)/pip install -e '.[dev,web,ros,cluster]'
	$(BIN)/vborders warm-up
	touch $(STAMP_BASE) $@

# Debian's Chromium drives the browser test (Playwright's own browser download is not used).
$(CHROMIUM):
	apt-get update -qq
	DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium

demo: $(STAMP_BASE)
	$(BIN)/vborders demo --out demo-output

lint: $(STAMP_ALL)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks

typecheck: $(STAMP_ALL)
	$(BIN)/mypy

pytest: $(STAMP_ALL) $(CHROMIUM)
	$(BIN)/python -m pytest -n 2

test: lint typecheck pytest

# Python 3.12 (ROS 2 Jazzy's): the ROS 2 wheels and numba have cp312 builds; lint and types
# are checked once, on 3.11.
$(STAMP_312): pyproject.toml
	$(PYTHON312) -m venv $(VENV312)
	$(VENV312)/bin/python -m pip install --upgrade pip setuptools wheel
	$(VENV312)/bin/pip install -e '.[dev,web,ros,cluster]'
	$(VENV312)/bin/vborders warm-up
	touch $@

test-py312: $(STAMP_312) $(CHROMIUM)
	$(VENV312)/bin/python -m pytest -n 2

bench: $(STAMP_ALL)
	for b in benchmarks/bench_*.py; do echo "== $$b"; $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) $(VENV312) demo-output .mypy_cache .pytest_cache .ruff_cache
