# pushlab: `make demo` and `make test` do everything on a fresh machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl
export PYTHONHASHSEED := 0

.PHONY: setup demo test test-all bench lint clean

$(STAMP): pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -c constraints.txt -e '.[dev,train,onnx,ray]'
	touch $(STAMP)

setup: $(STAMP)  ## idempotent: reinstalls only when pyproject.toml or constraints.txt change

demo: $(STAMP)  ## the headline in a few minutes: mixed, ppo, hip beside the paper (out/demo)
	rm -rf out/demo
	$(VENV)/bin/pushlab demo --out out/demo

test: $(STAMP)  ## the fast suite (slow tests excluded)
	$(PY) -m pytest -q

test-all: $(STAMP)
	$(PY) -m pytest -q -m ''

bench: $(STAMP)  ## every strategy: controlled vs raw steps/s, ratio and where the time goes
	$(VENV)/bin/pushlab bench --all

lint: $(STAMP)
	$(VENV)/bin/ruff check pushlab tests examples

clean:
	rm -rf out .pytest_cache .ruff_cache
