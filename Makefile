# `make demo` and `make test` set everything up from a clean clone (a virtualenv in .venv,
# the Rust engine built by maturin) and then run. Re-running rebuilds only what changed.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
RUST_SOURCES := $(shell find crates -name '*.rs' -o -name Cargo.toml) Cargo.toml

.PHONY: demo test install clean

demo: $(VENV)/.installed
	$(BIN)/uvrp demo

test: $(VENV)/.installed
	$(BIN)/python -m pytest
	cargo test --workspace --exclude uvrp-python

install: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml $(RUST_SOURCES)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

clean:
	rm -rf $(VENV) target
