# Every target sets up .venv on first use; a fresh machine needs only python3, gcc and make.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

# The study commands, from the one list of commands (armctl/commands.py, plain Python)
STUDIES := $(shell $(PYTHON) armctl/commands.py make-targets)

.PHONY: help setup derive test $(STUDIES) bench any-arm clean

help:
	@echo "make setup | derive | test | bench | clean, and one target per study:"
	@$(PYTHON) armctl/commands.py help

setup: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

derive: $(STAMP)
	$(PY) -m derive --links 2
	$(PY) -m derive --links 3
	$(PY) -m derive --links 2 --q1-zero hanging --out generated/arm2_hanging
	$(PY) -m derive --links 2 --q1-zero upright --out generated/arm2_upright

test: $(STAMP)
	$(PY) -m pytest -q

# make compare, make robustness, ...: `python -m armctl NAME` with its defaults
$(STUDIES): $(STAMP)
	$(PY) -m armctl $@

bench: $(STAMP)
	$(PY) -m bench
	$(PY) -m bench.cli_startup
	$(PY) -m bench.urdf

# every law on real arms of example-robot-data (about 10 minutes): docs/any-arm.md
any-arm: $(STAMP)
	$(PY) -m bench.any_arm

clean:
	rm -rf results .pytest_cache .cache build dist
