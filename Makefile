# armlab: `make demo` runs the flagship workflow, `make test` runs every test, `make test-fast` the quick ones.
# Each target creates .venv (Python 3.10+; python3.11 preferred) and builds what it needs; a second run
# reuses what is built.

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
export PYO3_PYTHON := $(abspath $(BIN)/python)
RUST_SRC := Cargo.toml $(wildcard Cargo.lock) $(shell find crates -name '*.rs' -o -name Cargo.toml)
PY_DIRS := $(wildcard python tests bench examples tools)

.PHONY: all build demo test test-fast test-rust test-python bench fuzz lint fmt clean

all: build

$(VENV)/.created:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q "maturin>=1.7,<2"
	touch $@

# Builds the Rust extension in release mode into python/armlab and installs the package (editable)
# with its runtime, test and dev dependencies.
$(VENV)/.built: $(VENV)/.created $(RUST_SRC) pyproject.toml
	$(BIN)/maturin develop --release --extras test,dev -q
	touch $@

build: $(VENV)/.built

# The demo needs only the runtime dependencies and the plot and symbolic extras (no test peers:
# Pinocchio, MuJoCo, Robotics Toolbox, Playwright); `make test` and `make build` install the rest.
$(VENV)/.demo-built: $(VENV)/.created $(RUST_SRC) pyproject.toml
	$(BIN)/maturin develop --release --extras plot,symbolic -q
	touch $@

demo: $(VENV)/.demo-built
	$(BIN)/armlab demo

test: test-rust test-python

test-rust:
	cargo test -p armlab-core -p armlab-raster --release -q

test-python: build
	$(BIN)/python -m pytest -q

# The edit-test loop: every Python test that needs no peer engine, browser or Dask cluster (the markers
# are set in tests/conftest.py). `make test` still runs everything.
test-fast: build
	$(BIN)/python -m pytest -q -m "not slow and not peers and not browser and not cluster"

# The long fuzz run (docs/reliability.md): mutated model files, bad API calls and bad commands in
# child processes under a timeout and a memory cap, for FUZZ_MINUTES (default 10); exits non-zero
# on any crash, hang, silent NaN or unclear error. The test suite runs a short one.
FUZZ_MINUTES ?= 10
fuzz: build
	$(BIN)/python -m tests.fuzz --minutes $(FUZZ_MINUTES) --seed $$(date +%Y%m%d)

bench: build
	$(BIN)/python bench/run.py
	$(BIN)/python bench/ik_bench.py
	cargo run -p armlab-core --release -q --example timing
	cargo bench -p armlab-core --bench core -- --warm-up-time 1 --measurement-time 2 --noplot

lint: build
	cargo fmt --all --check
	cargo clippy --workspace --all-targets --release -q -- -D warnings
	$(BIN)/ruff check $(PY_DIRS)
	$(BIN)/ruff format --check $(PY_DIRS)
	$(BIN)/lint-imports --no-logo
	$(BIN)/python tools/check_layout.py
	$(BIN)/python -m mypy.stubtest armlab._core

fmt: build
	cargo fmt --all
	$(BIN)/ruff format $(PY_DIRS)
	$(BIN)/ruff check --fix $(PY_DIRS)

clean:
	rm -rf $(VENV) target python/armlab/_core*.so out
