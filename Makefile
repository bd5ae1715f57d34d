# The two commands a fresh machine needs: `make demo` and `make test` (each sets up .venv first).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
SCENARIOS := scenarios/experiment1.yaml scenarios/experiment2.yaml

# pytest-xdist workers for `make test` and `make test-fast`: one per core (JOBS=1 for a plain run);
# ARGS: more pytest options, e.g. ARGS=--durations=15
JOBS ?= $(shell nproc)
ARGS ?=

.PHONY: setup demo test test-fast bench clean

$(BIN)/knoxel: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	@# Prefect creates and migrates its database on a server's first start (~8 s): do it here, so
	@# the first `knoxel` command after set-up does not pay for it. Nothing is left running.
	$(BIN)/knoxel server start >/dev/null && $(BIN)/knoxel server stop >/dev/null
	@touch $@

setup: $(BIN)/knoxel

demo: $(BIN)/knoxel
	$(BIN)/knoxel demo $(SCENARIOS) --data data

test: $(BIN)/knoxel
	$(BIN)/pytest -q -n $(JOBS) $(ARGS)

# Everything but the tests marked slow (the end-to-end runs and the others of 15 s or more): the quick loop
# while changing code.
test-fast: $(BIN)/knoxel
	$(BIN)/pytest -q -n $(JOBS) -m "not slow" $(ARGS)

bench: $(BIN)/knoxel
	$(BIN)/python benchmarks/run_all.py

clean:
	-test -x $(BIN)/knoxel && $(BIN)/knoxel server stop  # its home is about to go
	rm -rf $(VENV) .prefect
