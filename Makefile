# neatnav: one-command set-up, demo and tests. Only Python 3.11 + pip are assumed.
SHELL := /bin/bash
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
# apt-get runs as root in CI; elsewhere through sudo.
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
PACKAGES := footbot_sim ibug_controller neatgru_controller evolution_manager
# DDS stays on loopback. No fixed ROS_DOMAIN_ID: each launch takes a domain of its own (from its pid, see
# evolution_manager.ros.processes.default_domain_id; tests pick their own per-run ids), so two launches
# started through make never share one. A ROS_DOMAIN_ID set by the caller is used as it is.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
export RMW_IMPLEMENTATION := rmw_fastrtps_cpp

.PHONY: all venv demo results results-full results-full-report results-status test test-fast lint bench bench-sim bench-network bench-evolve bench-ros ibug209 clean

all: test

$(PY):
	@# The two ROS interface packages without a wheel are compiled (C/C++): install the Debian compilers
	@# when the machine has none (a fresh Debian with only Python 3.11 and pip).
	@command -v cc >/dev/null && command -v c++ >/dev/null || { \
		echo "installing gcc/g++ (Debian packages) for the ROS interface build"; \
		$(SUDO) apt-get update -qq && $(SUDO) apt-get install -y -qq --no-install-recommends gcc g++; }
	$(PYTHON) -m venv $(VENV) 2>/dev/null || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check --upgrade pip

# ROS interface packages without a wheel (tf2_msgs/TFMessage, neatnav_interfaces), generated + compiled.
INTERFACE_SOURCES := $(wildcard src/neatnav_interfaces/*.txt src/neatnav_interfaces/*.xml \
	src/neatnav_interfaces/msg/* src/neatnav_interfaces/srv/* scripts/interfaces/*/* scripts/interfaces/*/msg/*)

$(VENV)/.installed: $(PY) requirements.lock $(foreach p,$(PACKAGES),src/$(p)/setup.cfg) \
		scripts/build_interfaces.py $(INTERFACE_SOURCES)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.lock
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps $(foreach p,$(PACKAGES),-e src/$(p))
	$(PY) scripts/build_interfaces.py $(VENV)
	$(PY) scripts/ament_overlay.py $(VENV) $(PACKAGES)
	touch $@

venv: $(VENV)/.installed

demo: venv
	$(VENV)/bin/neatnav demo --out demo_out

# The committed replication (results/): a bearing campaign and a no-bearing campaign of both methods, then
# the report. The defaults are the size results/ was made at (3 runs x 20 generations bearing, tests every 5;
# 3 x 50 no-bearing), so `make results` remakes what is committed (same seeds, deterministic); about 25
# minutes of both cores. The paper's size is RESULTS_RUNS=20 RESULTS_GENERATIONS=1000 RESULTS_TEST_EVERY=25
# RESULTS_NB_RUNS=10 RESULTS_NB_GENERATIONS=5000 (`make results-full` runs exactly that, resumable).
# The campaigns live in $(RESULTS_RUNS_DIR) (ignored by git; re-running resumes or extends them).
RESULTS_RUNS ?= 3
RESULTS_GENERATIONS ?= 20
RESULTS_TEST_EVERY ?= 5
RESULTS_NB_RUNS ?= 3
RESULTS_NB_GENERATIONS ?= 50
RESULTS_NB_TEST_EVERY ?= 25
RESULTS_NICE ?= 10
RESULTS_RUNS_DIR ?= runs/results
RESULTS_OUT ?= results
results: venv
	nice -n $(RESULTS_NICE) $(VENV)/bin/neatnav campaign --experiment bearing --runs $(RESULTS_RUNS) --generations $(RESULTS_GENERATIONS) --test-every $(RESULTS_TEST_EVERY) --out $(RESULTS_RUNS_DIR)/bearing
	nice -n $(RESULTS_NICE) $(VENV)/bin/neatnav campaign --experiment no-bearing --runs $(RESULTS_NB_RUNS) --generations $(RESULTS_NB_GENERATIONS) --test-every $(RESULTS_NB_TEST_EVERY) --out $(RESULTS_RUNS_DIR)/no-bearing
	$(VENV)/bin/neatnav report $(RESULTS_RUNS_DIR) --out $(RESULTS_OUT) --paper-genomes ../shared/genomes/bearing_neat_gru

# The paper's campaigns at the paper's size (issue 20): 20 bearing runs per method x 1000 generations (tests
# every 25), 10 no-bearing runs per method x 5000, at low priority. Several hours of both cores: stop it
# at any time and run it again (here or on a fresh clone) to resume. Each finished run's small outputs
# are published to $(PAPER_OUT)/runs as it finishes (no checkpoints), ready to commit; the report is
# rebuilt from whatever has finished. `make results-status` says where it stands.
PAPER_RUNS_DIR ?= runs/paper
PAPER_OUT ?= results/paper
PAPER_NICE ?= 19
results-full: venv
	nice -n $(PAPER_NICE) $(VENV)/bin/neatnav campaign --experiment bearing --runs 20 --generations 1000 --test-every 25 --out $(PAPER_RUNS_DIR)/bearing --publish $(PAPER_OUT)/runs/bearing
	nice -n $(PAPER_NICE) $(VENV)/bin/neatnav campaign --experiment no-bearing --runs 10 --generations 5000 --out $(PAPER_RUNS_DIR)/no-bearing --publish $(PAPER_OUT)/runs/no-bearing
	$(MAKE) results-full-report

results-full-report: venv
	$(VENV)/bin/neatnav report $(PAPER_OUT)/runs --out $(PAPER_OUT)/report --paper-genomes ../shared/genomes/bearing_neat_gru

results-status: venv
	-$(VENV)/bin/neatnav campaign --status $(PAPER_RUNS_DIR)/bearing
	-$(VENV)/bin/neatnav campaign --status $(PAPER_RUNS_DIR)/no-bearing

test: lint
	$(PY) -m pytest -q tests

test-fast: venv
	$(PY) -m pytest -q -x tests -m "not slow"

# ruff (lint + format), the architecture contracts of pyproject.toml [tool.importlinter] (layers, rclpy, no cycles), mypy.
lint: venv
	$(VENV)/bin/ruff check src tests scripts benchmarks examples
	$(VENV)/bin/ruff format --check --quiet src tests scripts benchmarks examples
	$(VENV)/bin/lint-imports
	$(VENV)/bin/mypy

bench: bench-sim bench-network bench-evolve bench-ros

bench-sim bench-network bench-evolve bench-ros: bench-%: venv
	$(VENV)/bin/neatnav bench $*

# The paper's I-Bug 2 experiment on the 209 test mazes of ../shared (about 10 s).
ibug209: venv
	$(VENV)/bin/neatnav ibug --envs ../shared/datasets/kim209/envs --out runs/ibug209 --overwrite

clean:
	rm -rf $(VENV) demo_out .pytest_cache
