# The README's two commands: `make run` (baseline scenario) and `make test` (test suite).
# Both create the virtual environment from the project's own files on first use.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.edtsim-installed

.PHONY: run test lint bench studies clean-venv

# the compiled kernels (setup.py, components/kernels/*.pyx, edtsim/kernels/*.pyx) are built by the install: a change rebuilds them
$(STAMP): pyproject.toml setup.py $(wildcard components/kernels/*.pyx edtsim/kernels/*.pyx)
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip wheel 'setuptools>=77'
	$(PY) -m pip install --quiet -e '.[all]'
	touch $(STAMP)

run: $(STAMP)
	$(VENV)/bin/edtsim run

test: $(STAMP)
	$(PY) -m pytest -q

lint: $(STAMP)
	$(VENV)/bin/ruff check . && $(VENV)/bin/lint-imports

# The benchmark suite of docs/performance.md: `make bench TEMPEST=/path/to/tempest` also times
# TEMPEST's day next to edtsim's (benchmarks/suite.py says how to build it); BENCH_ARGS=--quick
# shortens every section but the day.
bench: $(STAMP)
	$(PY) benchmarks/suite.py $(if $(TEMPEST),--tempest $(TEMPEST)) $(BENCH_ARGS)
	$(PY) benchmarks/bench_models.py

studies: $(STAMP)
	$(VENV)/bin/edtsim studies --sweeps --out runs/studies

clean-venv:
	rm -rf $(VENV)
