# `make demo` and `make test` set everything up from a clean clone (a virtualenv in .venv,
# the Rust engine built by maturin) and then run. Re-running rebuilds only what changed.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
RUST_SOURCES := $(shell find crates -name '*.rs' -o -name Cargo.toml) Cargo.toml

.PHONY: demo test install clean browser

demo: $(VENV)/.installed
	$(BIN)/uvrp demo

test: $(VENV)/.installed browser
	$(BIN)/python -m pytest
	cargo clippy --workspace --all-targets --quiet -- -D warnings
	cargo test --workspace --exclude uvrp-python

install: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml $(RUST_SOURCES)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

clean:
	rm -rf $(VENV) target

# The replay's browser test drives Debian's chromium through chromium-driver.
browser:
	@command -v chromium >/dev/null && command -v chromedriver >/dev/null || { \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq chromium chromium-driver; }
