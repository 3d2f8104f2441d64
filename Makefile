# neatnav: one-command set-up, demo and tests. Only Python 3.11 + pip are assumed.
SHELL := /bin/bash
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
PACKAGES := footbot_sim ibug_controller neatgru_controller evolution_manager
# DDS stays on loopback, on our own domain (tests pick their own per-run domain ids).
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export ROS_DOMAIN_ID ?= 57
export RMW_IMPLEMENTATION := rmw_fastrtps_cpp

.PHONY: all venv demo test test-fast lint bench bench-sim bench-network bench-evolve bench-ros ibug209 clean

all: test

$(PY):
	$(PYTHON) -m venv $(VENV) 2>/dev/null || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check --upgrade pip

$(VENV)/.installed: $(PY) requirements.lock $(foreach p,$(PACKAGES),src/$(p)/setup.cfg)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.lock
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps $(foreach p,$(PACKAGES),-e src/$(p))
	$(PY) scripts/ament_overlay.py $(VENV) $(PACKAGES)
	touch $@

venv: $(VENV)/.installed

demo: venv
	$(VENV)/bin/neatnav demo --out demo_out

test: venv
	$(VENV)/bin/ruff check src tests scripts benchmarks
	$(PY) -m pytest -q tests

test-fast: venv
	$(PY) -m pytest -q -x tests -m "not slow"

lint: venv
	$(VENV)/bin/ruff check src tests scripts benchmarks

bench: bench-sim bench-network bench-evolve bench-ros

bench-sim bench-network bench-evolve bench-ros: bench-%: venv
	$(VENV)/bin/neatnav bench $*

clean:
	rm -rf $(VENV) demo_out .pytest_cache
