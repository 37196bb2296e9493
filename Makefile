# Two commands on a fresh machine: `make run` and `make test`. Each bootstraps .venv/ on first use.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test bench lint clean clean-cache

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/syncpath run

test: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest -q -n 2 --durations=25

bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

clean: clean-cache
	rm -rf $(VENV) out build *.egg-info src/*.egg-info

# compiled code lives in one directory per version of the sources (syncpath/compile_cache.py);
# the checks that passed are remembered by scenario and version (syncpath/check_cache.py)
clean-cache:
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete
	rm -rf "$${SYNCPATH_CODEGEN_DIR:-$${XDG_CACHE_HOME:-$$HOME/.cache}/syncpath/codegen}"
	rm -rf "$${XDG_CACHE_HOME:-$$HOME/.cache}/syncpath/numba"
	rm -rf "$${XDG_CACHE_HOME:-$$HOME/.cache}/syncpath/checks"
