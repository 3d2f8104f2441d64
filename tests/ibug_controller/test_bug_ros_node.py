"""A zoo algorithm as a ROS 2 node: `neatnav launch --controller alg2` (the ibug node with `algorithm:=alg2`)
drives the simulator node over DDS (loopback, a domain of its own) exactly as the in-process run."""

from __future__ import annotations

import itertools
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[2]
TICKS = 400


_DOMAINS = itertools.count()


def _ros_env() -> tuple[dict[str, str], int]:
    """The environment of a domain of its own: one per call (test) and pytest process."""
    domain = 100 + (os.getpid() * 11 + 3 + next(_DOMAINS)) % 120
    env = dict(os.environ)
    env.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    from footbot_sim.ros_config import apply_loopback_profile

    apply_loopback_profile(env)
    return env, domain


def _in_process(env_path: Path) -> tuple[bool, int, float]:
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.environment import load_environment
    from footbot_sim.episode import run_episodes
    from footbot_sim.sensors import IBUG_24
    from footbot_sim.world import WorldBatch
    from ibug_controller.nodes.ibug_node import bug_policy

    worlds = WorldBatch.from_environments([load_environment(env_path)])
    params = EpisodeParams(time_limit_ticks=TICKS, max_wheel_cm_s=None)
    result = run_episodes(worlds, IBUG_24, params, bug_policy("alg2"), np.zeros(1, dtype=np.int32))
    return bool(result.success[0]), int(result.steps[0]), float(result.path_length_m[0])


def test_alg2_node_over_dds_matches_in_process(tmp_path: Path, kim209_dir: Path) -> None:
    env_path = kim209_dir / "rand_env_3.png"
    env, domain = _ros_env()
    command = [sys.executable, "-m", "neatnav.cli", "launch", "--env", str(env_path), "--controller", "alg2"]
    command += ["--sensor-source", "status", "--time-limit-ticks", str(TICKS), "--domain-id", str(domain)]
    command += ["--log-dir", str(tmp_path / "logs"), "--timeout", "120"]
    done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=300, cwd=REPO)
    assert done.returncode == 0, done.stderr + done.stdout
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["exit_codes"] == {"simulator": 0, "controller": 0}
    assert "bug algorithm alg2" in (tmp_path / "logs" / "controller.log").read_text()
    success, steps, path = _in_process(env_path)
    status = report["status"]
    assert status["done"] and status["success"] == success
    assert status["tick"] == steps and status["path_length_m"] == path  # status source: bit-exact


def test_unknown_algorithm_parameter_is_refused() -> None:
    from ibug_controller.nodes.ibug_node import bug_policy

    with pytest.raises(ValueError, match="unknown bug algorithm 'tangent'"):
        bug_policy("tangent")


def test_bug_node_executable_drives_the_simulator(tmp_path: Path, kim209_dir: Path, monkeypatch) -> None:
    """`ros2 run ibug_controller bug_node --ros-args -p algorithm:=com1` runs `lib/ibug_controller/bug_node`
    (the ament overlay's link to the console script): started that way beside a simulator node, it drives
    the episode over DDS to the in-process result of the same algorithm."""
    from evolution_manager.ros.episode_watcher import ros_session, watch_episode
    from evolution_manager.ros.launch import config_file, simulator_params
    from evolution_manager.ros.processes import start_node, stop_node

    executable = Path(sys.prefix) / "lib" / "ibug_controller" / "bug_node"
    assert executable.is_file(), f"{executable} missing: `make venv` writes the ament overlay"
    env_path = kim209_dir / "rand_env_3.png"
    env, domain = _ros_env()
    for key in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE"):
        monkeypatch.setenv(key, env[key])
    sim_params = simulator_params(env_path, "ibug_24", True, 1.0, "bot0", clamp=False, time_limit_ticks=TICKS)
    sim = start_node("footbot_sim.nodes.simulator_node", sim_params, domain, tmp_path / "simulator.log")
    args = [str(executable), "--ros-args", "--params-file", str(config_file("ibug_controller.yaml"))]
    args += ["-p", "algorithm:=com1", "-p", "sensor_source:=status"]
    with (tmp_path / "controller.log").open("wb") as log:
        ctl = subprocess.Popen(args, env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        with ros_session():
            outcome = watch_episode("bot0", None, timeout_s=120.0, sensors="ibug_24")
    finally:
        codes = [stop_node(sim), stop_node(ctl)]
    assert codes == [0, 0], (tmp_path / "controller.log").read_text()
    assert "bug algorithm com1" in (tmp_path / "controller.log").read_text()
    assert outcome.status is not None and outcome.status["done"] and not outcome.timed_out

    from footbot_sim.engine import EpisodeParams
    from footbot_sim.environment import load_environment
    from footbot_sim.episode import run_episodes
    from footbot_sim.sensors import IBUG_24
    from footbot_sim.world import WorldBatch
    from ibug_controller.nodes.ibug_node import bug_policy

    worlds = WorldBatch.from_environments([load_environment(env_path)])
    params = EpisodeParams(time_limit_ticks=TICKS, max_wheel_cm_s=None)
    result = run_episodes(worlds, IBUG_24, params, bug_policy("com1"), np.zeros(1, dtype=np.int32))
    assert outcome.status["success"] == bool(result.success[0])
    assert outcome.status["tick"] == int(result.steps[0])
    assert outcome.status["path_length_m"] == float(result.path_length_m[0])
