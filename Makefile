# railsim: `make demo` and `make test` work on a fresh machine; the first
# target that needs it creates .venv/ and installs the project into it.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
SOURCES := pyproject.toml setup.py $(wildcard generated/*) $(wildcard modelgen/*.py) $(wildcard modelgen/runtime/*.h) modelgen/runtime/_runtime.pyx
export RAILSIM_CACHE ?= $(CURDIR)/.cache/railsim

.PHONY: all venv build generate check test lint bench bench-study demo clean

all: build

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(STAMP): $(VENV)/bin/python $(SOURCES)
	$(PY) -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

venv build: $(STAMP)

generate: $(STAMP)        ## derive the vehicle again and rewrite generated/
	$(VENV)/bin/modelgen build
	$(PY) -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

check: $(STAMP)           ## generated/ is in sync with modelgen/
	$(VENV)/bin/modelgen check

lint: $(STAMP)
	$(VENV)/bin/ruff check modelgen railsim tests bench

test: $(STAMP)
	$(VENV)/bin/modelgen check
	$(PY) -m pytest -q

bench: $(STAMP)
	$(PY) bench/run.py

bench-study: $(STAMP)     ## the paper's L25 study on 2 workers, and the parallel efficiency (about 15 min)
	$(PY) bench/study.py

demo: $(STAMP)
	$(PY) -m railsim.demo

clean:
	rm -rf build *.egg-info railsim/*.so modelgen/*.so modelgen/runtime/_runtime.c .cache
