# lissom developer commands. Every target installs what it needs on first use:
#   make demo    simulate the human-to-robot hand-over and write its report (out/handover/)
#   make demo-otg plan a 7-DoF trajectory and write a plot (out/otg_demo.png)
#   make test    formatting, lints, Rust tests, Python tests (incl. >= 1e5 problems vs Ruckig)
#   make bench   side-by-side benchmark against Ruckig, written to bench/runs/<date>-<what>/
#   make campaign  N hand-overs drawn from the default distribution (docs/campaign.md), out/campaign/
#
# Needs python3 (with venv) and a Rust toolchain with rustfmt and clippy; .ci/run installs them
# on a fresh Debian machine. Python tools go into .venv, pinned by constraints.txt.

SHELL := bash
.SHELLFLAGS := -euo pipefail -c
.DEFAULT_GOAL := test

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
export VIRTUAL_ENV := $(abspath $(VENV))
export PATH := $(VIRTUAL_ENV)/bin:$(PATH)
export MPLBACKEND ?= Agg

DEPS_STAMP := $(VENV)/.deps.stamp
BUILD_STAMP := $(VENV)/.build.stamp

# What goes into the extension module. maturin installs python/ in editable mode, so Python
# changes need no rebuild; they are listed so that a changed package layout is re-installed.
BUILD_INPUTS := Cargo.toml Cargo.lock pyproject.toml \
	$(shell find crates -type f \( -name '*.rs' -o -name Cargo.toml \) 2>/dev/null) \
	$(shell find python/lissom -type f \( -name '*.py' -o -name '*.pyi' \) 2>/dev/null)

PY_DIRS := python bench examples

.PHONY: test demo demo-otg bench bench-rust trials campaign fmt lint build deps clean-stamps

N ?= 1000
SEED ?= 0

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(DEPS_STAMP): requirements-dev.txt constraints.txt | $(BIN)/python
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -c constraints.txt -r requirements-dev.txt
	touch $@

$(BUILD_STAMP): $(DEPS_STAMP) $(BUILD_INPUTS)
	$(BIN)/maturin develop --release
	touch $@

deps: $(DEPS_STAMP)

build: $(BUILD_STAMP)

lint: $(DEPS_STAMP)
	cargo fmt --all -- --check
	cargo clippy --workspace --all-targets -- -D warnings
	$(BIN)/ruff check $(PY_DIRS)
	$(BIN)/ruff format --check $(PY_DIRS)

test: $(BUILD_STAMP) lint
	cargo test --workspace --release
	$(BIN)/python -m pytest

demo: $(BUILD_STAMP)
	MUJOCO_GL=egl $(BIN)/lissom handover --out out/handover

demo-otg: $(BUILD_STAMP)
	$(BIN)/python examples/01_otg_position.py

bench: $(BUILD_STAMP)
	$(BIN)/python bench/otg_bench.py

campaign: $(BUILD_STAMP)
	$(BIN)/lissom campaign --n $(N) --seed $(SEED) --out out/campaign --progress

bench-rust:
	cargo bench -p lissom-otg

# The long differential run against Ruckig: 1e7 problems (about 35 min on 2 cores).
trials: $(BUILD_STAMP)
	LISSOM_OTG_TRIALS=10000000 $(BIN)/python -m pytest -q -s python/tests/test_otg_vs_ruckig.py

fmt: $(DEPS_STAMP)
	cargo fmt --all
	$(BIN)/ruff format $(PY_DIRS)
	$(BIN)/ruff check --fix $(PY_DIRS)

clean-stamps:
	rm -f $(DEPS_STAMP) $(BUILD_STAMP)
