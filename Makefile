# Every target sets up .venv on first use; a fresh machine needs only python3, gcc and make.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

# The study commands, from the one list of commands (armctl/commands.py, plain Python)
STUDIES := $(shell $(PYTHON) armctl/commands.py make-targets)

.PHONY: help setup derive test docs-check $(STUDIES) bench any-arm clean

help:
	@echo "make setup | derive | test | docs-check | bench | any-arm | clean, and one target per study"
	@echo "(ARGS=\"...\" passes options to it: make compare ARGS=\"--duration 40\"):"
	@$(PYTHON) armctl/commands.py help

setup: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# the four committed models in one command, one process per core (the same files as
# `python -m derive --links 2`, `--links 3`, `--links 2 --q1-zero hanging`, `... upright`)
derive: $(STAMP)
	$(PY) -m derive --committed

# the tests in parallel, one worker per core (pytest-xdist)
test: $(STAMP)
	$(PY) -m pytest -q -n auto

# The code in README.md and docs/*.md: the doc tests, then every shell block run as shown
# in a copy of the tree (tests/doc_blocks.py says how a block is marked)
docs-check: $(STAMP)
	$(PY) -m pytest -q -p no:cacheprovider tests/test_docs.py tests/test_contributing.py tests/test_examples.py
	$(PY) -m tests.doc_blocks

# make compare, make robustness, ...: `python -m armctl NAME` with its defaults, or ARGS
$(STUDIES): $(STAMP)
	$(PY) -m armctl $@ $(ARGS)

bench: $(STAMP)
	$(PY) -m bench
	$(PY) -m bench.cli_startup
	$(PY) -m bench.urdf
	$(PY) -m bench.derivation
	$(PY) -m bench.identification
	$(PY) -m bench.export_timing
	$(PY) -m bench.lean_c
	$(PY) -m bench.regroup
	$(PY) -m bench.arm_loops
	$(PY) -m bench.placement

# every law on real arms of example-robot-data (about 10 minutes): docs/any-arm.md
any-arm: $(STAMP)
	$(PY) -m bench.any_arm

clean:
	rm -rf results .pytest_cache .cache build dist
