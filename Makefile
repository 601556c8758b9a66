# pushlab: `make demo` and `make test` do everything on a fresh machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl
export PYTHONHASHSEED := 0

.PHONY: setup demo test test-all bench lint clean check-lerobot

$(STAMP): pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -c constraints.txt -e '.[dev,train,onnx,minari,ray]'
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

# lerobot needs Python 3.12 (its last 3.11 release pins an older torch): its own venv, not CI.
LEROBOT_PYTHON ?= $(firstword $(wildcard $(HOME)/.pyenv/versions/3.12*/bin/python3.12) python3.12)
LEROBOT_VENV := .venv-lerobot
LEROBOT_RECIPE ?= datasets/mixed-demos-small.yaml

check-lerobot: $(STAMP)  ## build $(LEROBOT_RECIPE) as LeRobot v3.0 and load it with the real lerobot
	test -x $(LEROBOT_VENV)/bin/python || $(LEROBOT_PYTHON) -m venv $(LEROBOT_VENV)
	$(LEROBOT_VENV)/bin/python -m pip install -q 'lerobot[dataset]'
	rm -rf out/check-lerobot
	$(VENV)/bin/pushlab dataset build $(LEROBOT_RECIPE) --out out/check-lerobot --format lerobot --workers 2
	$(LEROBOT_VENV)/bin/python datasets/check_lerobot.py out/check-lerobot

lint: $(STAMP)
	$(VENV)/bin/ruff check pushlab tests examples

clean:
	rm -rf out .pytest_cache .ruff_cache
