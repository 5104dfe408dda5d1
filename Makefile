# bmfcp: `make demo` sets everything up and runs the paper's case studies; `make test` runs the tests.
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test test-all venv bench clean lint

$(STAMP): pyproject.toml
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "need $(PYTHON) (set PYTHON=...)"; exit 1; }
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test]"
	@touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(PY) -m bmfcp.boundary.demo --out out

# make test: the suite in JOBS processes (pytest-xdist; a file's tests stay in one process, so its
# module fixtures compile and fly once; the processes share the compiled programs through the
# cache folder, tests/conftest.py). JOBS=1: one process. The whole suite has passed in two, on a
# fresh cache (tests/README.md). make test-all: the tests marked slow too
# (pyproject.toml's [tool.pytest.ini_options]; tests/README.md lists them and why).
JOBS ?= 2
PYTEST_JOBS = $(if $(filter-out 1,$(JOBS)),-n $(JOBS) --dist loadfile)

test: $(STAMP)
	$(PY) -m pytest -q $(PYTEST_JOBS)

test-all: $(STAMP)
	$(PY) -m pytest -q $(PYTEST_JOBS) -m ""

lint: $(STAMP)
	$(VENV)/bin/lint-imports

bench: $(STAMP)
	$(PY) -m pip install --quiet -e ".[bench]"
	$(PY) benchmarks/run_all.py

clean:
	rm -rf out .pytest_cache .jax_cache
