"""The packages' public names, imported as a user does (a fresh interpreter: tests/ shadows nothing there)."""

from __future__ import annotations

import subprocess
import sys

PROBE = """
import sys
import footbot_sim, ibug_controller, neatgru_controller, evolution_manager
heavy = sorted(m for m in ("numba", "rclpy", "matplotlib", "gymnasium") if m in sys.modules)
from footbot_sim import (load_environment, generate_environment, WorldBatch, Engine, EpisodeParams,
                         EVOLVED_12, IBUG_24, RANGE_ONLY, SensorConfig, run_episodes, FunctionPolicy)
from ibug_controller import IBugPolicy
from neatgru_controller import load_genome, save_genome, Network, GenomePolicy, Population, load_config
from evolution_manager import make_task, make_evaluator, evolve, StdoutReporter, StatisticsReporter
names = [load_environment, generate_environment, WorldBatch, Engine, EpisodeParams, EVOLVED_12,
         IBUG_24, RANGE_ONLY, SensorConfig, run_episodes, FunctionPolicy, IBugPolicy, load_genome,
         save_genome, Network, GenomePolicy, Population, load_config, make_task, make_evaluator, evolve,
         StdoutReporter, StatisticsReporter]
undocumented = [getattr(n, "__name__", "?") for n in names if callable(n) and not (n.__doc__ or "").strip()]
print(heavy, undocumented, "footbot_sim" in dir(footbot_sim) or "Engine" in dir(footbot_sim))
"""


def test_public_names_import_lazily_and_are_documented() -> None:
    done = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[] [] True"


def test_unknown_name_is_an_attribute_error() -> None:
    probe = "import footbot_sim\ntry:\n    footbot_sim.Nope\nexcept AttributeError as e:\n    print(e)"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "module 'footbot_sim' has no attribute 'Nope'"
