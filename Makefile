# m2acd: one entry point for building, testing and benchmarking.
#   make test   creates .venv if missing, installs what the tests need, builds the Python module,
#               runs `cargo test --workspace` and `pytest`.
#   make bench  criterion benchmarks + the Python comparison scripts (installs their extra deps).
#   make fmt / make lint   rustfmt, clippy -D warnings.
SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
DEPS_STAMP := $(VENV)/.m2acd-deps
export VIRTUAL_ENV := $(abspath $(VENV))
export PATH := $(abspath $(VENV))/bin:$(PATH)

.PHONY: test rust-test py-test develop deps bench fmt lint

test: deps
	cargo test --workspace
	$(MAKE) develop
	$(MAKE) py-test

rust-test:
	cargo test --workspace

# pytest exits 5 when it collects no test; that is not a failure while python/tests is empty.
py-test:
	$(PY) -m pytest python/tests -q; rc=$$?; if [ $$rc -eq 5 ]; then echo "pytest: no tests collected"; rc=0; fi; exit $$rc

# Builds the extension with the dev profile (optimised, see Cargo.toml) into .venv.
develop: deps
	$(VENV)/bin/maturin develop --quiet

$(PY):
	python3 -m venv $(VENV)

# The runtime, [test], [train] and [distributed] requirements of pyproject.toml, installed once per change of it.
deps: $(DEPS_STAMP)
$(DEPS_STAMP): pyproject.toml | $(PY)
	$(PIP) install --quiet --upgrade pip
	$(PY) -c 'import tomllib; p = tomllib.load(open("pyproject.toml", "rb")); b = p["build-system"]["requires"]; d = p["project"]; o = d["optional-dependencies"]; print("\n".join(b + d["dependencies"] + o["test"] + o["train"] + o["distributed"]))' > $(VENV)/requirements.txt
	$(PIP) install --quiet -r $(VENV)/requirements.txt
	touch $@

bench: deps
	cargo bench --workspace
	$(VENV)/bin/maturin develop --release --quiet
	$(PIP) install --quiet -r benches/requirements.txt
	set -e; for s in benches/*.py; do echo "== $$s"; $(PY) $$s; done

fmt:
	cargo fmt --all

lint:
	cargo fmt --all -- --check
	cargo clippy --workspace --all-targets -- -D warnings
