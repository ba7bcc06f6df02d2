# Every target sets up .venv on first use; a fresh machine needs only python3, gcc and make.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: setup derive test compare robustness tune hardware bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

derive: $(STAMP)
	$(PY) -m derive --links 2
	$(PY) -m derive --links 3

test: $(STAMP)
	$(PY) -m pytest -q

compare: $(STAMP)
	$(PY) -m sim.compare

robustness: $(STAMP)
	$(PY) -m sim.robustness

tune: $(STAMP)
	$(PY) -m sim.tune

hardware: $(STAMP)
	$(PY) -m sim.hardware

bench: $(STAMP)
	$(PY) -m bench

clean:
	rm -rf results .pytest_cache .cache
