# One-command set-up: every target creates and fills the virtual environment itself.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
NODE_PKGS := prpd_sim_node prpd_perception prpd_policy_node
TEST_WORKERS ?= 2

export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export RMW_IMPLEMENTATION := rmw_fastrtps_cpp
export AMENT_PREFIX_PATH := $(CURDIR)/$(VENV)
export PYTHONUNBUFFERED := 1

.PHONY: help venv test test-long run lint bench clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*##' $(MAKEFILE_LIST) | sed 's/:.*##/\t/'

$(STAMP): requirements.txt pyproject.toml $(wildcard prpd_*_node/setup.py prpd_perception/setup.py)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade "pip<26" "setuptools<80" wheel
	$(BIN)/pip install -q -r requirements.txt
	$(BIN)/pip install -q --no-deps --no-build-isolation -e . $(foreach p,$(NODE_PKGS),$(if $(wildcard $(p)/setup.py),-e ./$(p)))
	touch $(STAMP)

venv: $(STAMP)  ## create .venv and install everything (pinned)

test: $(STAMP)  ## the default test suite (what CI runs), on TEST_WORKERS processes (default 2)
	$(BIN)/python -m pytest -m "not slow" -n $(TEST_WORKERS) --dist loadfile --durations=10 tests

test-long: $(STAMP)  ## the long tests (full physics bars, smoke training)
	$(BIN)/python -m pytest -m slow tests

run: $(STAMP)  ## the main job on the embedded default
	$(BIN)/prpd main

lint: $(STAMP)  ## ruff
	$(BIN)/ruff check .

bench: $(STAMP)  ## simulator benchmark table (all resolutions, 64/128 envs, 1 and 2 workers)
	$(BIN)/prpd sim bench --resolutions 70,60,50,40,30,20,10 --envs 64,128 --workers 1,2 --steps 20 --budget-s 300 --json runs/bench/sim_bench.json

clean:  ## remove the venv and run outputs
	rm -rf $(VENV) runs
