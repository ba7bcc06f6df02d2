# Every target sets up .venv on first use; a fresh machine needs only python3, gcc and make.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: setup derive test compare readings robustness tune hardware bench clean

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

compare: $(STAMP)
	$(PY) -m sim.compare

readings: $(STAMP)
	$(PY) -m sim.readings

robustness: $(STAMP)
	$(PY) -m sim.robustness

tune: $(STAMP)
	$(PY) -m sim.tune

hardware: $(STAMP)
	$(PY) -m sim.hardware

bench: $(STAMP)
	$(PY) -m bench
	$(PY) -m bench.cli_startup
	$(PY) -m bench.urdf

clean:
	rm -rf results .pytest_cache .cache build dist
