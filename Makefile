# Two commands do all the set-up on a fresh machine with Python >= 3.11:
#   make repro   builds .venv if missing, then rebuilds every figure (dvc repro --all-pipelines: dvc.yaml,
#                chains/<kind>/dvc.yaml and record/dvc.yaml)
#   make test    builds .venv if missing, then runs the whole test suite
#   make screenshots   docs/viewer/<experiment>.png from recordings/ (after make repro; needs chromium)
PYTHON ?= python3
VENV := .venv
BIN := $(CURDIR)/$(VENV)/bin
export DVC_NO_ANALYTICS := 1

.PHONY: repro test bench screenshots

# The install: uv, itself installed from the registry into the venv by pip, installs pyproject.toml's
# dependencies at constraints.txt's versions (the ones pip resolves) in about a sixth of the CPU time pip takes
# (note-dvcown: a cold install, empty caches); if uv cannot be had or fails, pip does the same install.
# --compile-bytecode writes the .pyc files at install, as pip does: where Python may not write them at
# import (PYTHONDONTWRITEBYTECODE set, as on the CI machine), every process would otherwise compile the
# packages it imports from source (pandas, matplotlib, numba and dask: 4.2 s against 1.4 s a process).
UV ?= uv
$(VENV)/.installed: pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	( $(BIN)/python -m pip install --quiet --disable-pip-version-check '$(UV)' \
	  && $(BIN)/uv pip install --quiet --compile-bytecode --python $(BIN)/python -c constraints.txt -e '.[test]' ) \
	  || { echo "uv could not be installed or failed: installing with pip"; \
	       $(BIN)/python -m pip install --quiet --disable-pip-version-check -c constraints.txt -e '.[test]'; }
	touch $@

repro: $(VENV)/.installed
	PATH="$(BIN):$$PATH" $(BIN)/python -m pipeline.dag
	PATH="$(BIN):$$PATH" $(BIN)/dvc repro --all-pipelines

test: $(VENV)/.installed
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	PATH="$(BIN):$$PATH" $(BIN)/python -m pytest -n 2 --dist loadfile

bench: $(VENV)/.installed
	PATH="$(BIN):$$PATH" $(BIN)/python benchmarks/throughput.py

screenshots: $(VENV)/.installed
	PATH="$(BIN):$$PATH" $(BIN)/python tools/screenshots.py
