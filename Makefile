# The README's two commands: `make run` (baseline scenario) and `make test` (test suite).
# Both create the virtual environment from the project's own files on first use.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.edtsim-installed

.PHONY: run test lint bench studies clean-venv

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip wheel
	$(PY) -m pip install --quiet -e '.[all]'
	touch $(STAMP)

run: $(STAMP)
	$(VENV)/bin/edtsim run

test: $(STAMP)
	$(PY) -m pytest -q

lint: $(STAMP)
	$(VENV)/bin/ruff check . && $(VENV)/bin/lint-imports

bench: $(STAMP)
	$(PY) benchmarks/bench_baseline.py
	$(PY) benchmarks/bench_environment.py
	$(PY) benchmarks/bench_sweep.py

studies: $(STAMP)
	$(VENV)/bin/edtsim studies --sweeps --out runs/studies

clean-venv:
	rm -rf $(VENV)
