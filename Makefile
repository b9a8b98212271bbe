# gtctlc — the two set-up commands are `make run` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
CONFIG ?=
ARGS ?=

.PHONY: run test lint bench mutate docs clean

# What pip and setuptools print goes to $(PIP_LOG), shown only when an install fails:
# `make run` prints gtctlc's output alone.
PIP_LOG := $(VENV)/pip.log
QUIET_PIP = > $(PIP_LOG) 2>&1 || { cat $(PIP_LOG); echo "make: pip failed (log: $(PIP_LOG))"; exit 1; }

$(BIN)/python:
	@$(PYTHON) -m venv $(VENV)
	@$(BIN)/python -m pip install --quiet --upgrade pip $(QUIET_PIP)

# Stamp files: reinstall only when pyproject.toml changes.
$(VENV)/.installed: pyproject.toml | $(BIN)/python
	@$(BIN)/python -m pip install --quiet -e . $(QUIET_PIP)
	@touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	@$(BIN)/python -m pip install --quiet -e ".[test,dev,docs]" $(QUIET_PIP)
	@touch $@ $(VENV)/.installed $(VENV)/.installed-docs

$(VENV)/.installed-docs: pyproject.toml | $(BIN)/python
	@$(BIN)/python -m pip install --quiet -e ".[docs]" $(QUIET_PIP)
	@touch $@ $(VENV)/.installed

run: $(VENV)/.installed
	@$(BIN)/gtctlc run $(CONFIG) $(ARGS)

# Both cores (pytest-xdist; a module's tests stay on one worker, see tests/conftest.py)
# and branch coverage of gtctlc, worker processes included; under 90 % fails the run.
# COVERAGE_FILE is absolute so that processes started in a test's own folder (the CLI's
# workers) write their data here, where it is combined, and not into that folder.
# PYTHONDONTWRITEBYTECODE is unset: the many Python processes a run starts (the CLI's,
# its workers, the notebooks') then import gtctlc's compiled modules, and pytest keeps
# its assertion-rewritten test modules, instead of compiling them again in each.
test: $(VENV)/.installed-test
	env -u PYTHONDONTWRITEBYTECODE COVERAGE_FILE=$(CURDIR)/.coverage $(BIN)/python -m pytest -n 2 --dist loadgroup --cov --cov-report=term-missing:skip-covered \
		--cov-fail-under=90 $(ARGS)

lint: $(VENV)/.installed-test
	$(BIN)/ruff check gtctlc tests benchmarks
	$(BIN)/mypy gtctlc

# Mutation testing of the core (mutation/README.md); MUTANTS="gtctlc.sim.disturbance*" for
# a subset. Long: not part of CI.
mutate: $(VENV)/.installed-test
	$(BIN)/mutmut run --max-children 2 $(MUTANTS)
	$(BIN)/python mutation/report.py

# The documentation site into docs/_build/html, warnings as errors, offline (MathJax from
# a wheel, no intersphinx). The notebooks run once and their outputs are cached in
# docs/_build/.jupyter_cache until a notebook changes (DOCS_EXECUTE=off skips them;
# NOTEBOOK_DURATION=2 shortens their simulated horizon [s]).
DOCS_EXECUTE ?= cache
NOTEBOOK_DURATION ?=
docs: $(VENV)/.installed-docs
	env GTCTLC_DOCS_EXECUTE=$(DOCS_EXECUTE) \
		$(if $(NOTEBOOK_DURATION),GTCTLC_NOTEBOOK_DURATION=$(NOTEBOOK_DURATION)) \
		$(BIN)/sphinx-build -W --keep-going -q -b html docs docs/_build/html
	@echo "docs: docs/_build/html/index.html"

bench: $(VENV)/.installed-test
	$(BIN)/python -m benchmarks $(ARGS)

clean:
	rm -rf $(VENV) build dist *.egg-info docs/_build docs/generated
