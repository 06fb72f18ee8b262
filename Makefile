# Two entry points for a fresh clone:
#   make bench   set up and run the main job (the simulated bench)
#   make test    set up and run the whole test suite
# the interpreter for .venv: the distribution's python3 where it can make a venv, as it
# is the faster build (tools/pick-python says why); `make PY=...` picks another
PY      ?= $(shell sh tools/pick-python || echo python3)
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed

.PHONY: bench test lint decode-demo benchmark clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

bench: $(STAMP)
	$(BIN)/navd bench

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/pytest -q

benchmark: $(STAMP)
	$(BIN)/python tools/bench_decode.py

clean:
	rm -rf $(VENV) build *.egg-info
