"""Nodes stop as `ros2 launch` and a terminal stop them: one SIGINT, two in a row (Ctrl-C reaches every
process of the group and launch sends its own), or SIGTERM. Each must exit with status 0 and no traceback,
whenever the second signal lands (at once, or while the node is already cleaning up)."""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import pytest
from rosutil import domain_id, node_process

pytestmark = pytest.mark.ros


def _wait_for(log: Path, text: str, process: subprocess.Popen[bytes], timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while text not in log.read_text(errors="replace"):
        assert process.poll() is None, f"the node exited early:\n{log.read_text(errors='replace')}"
        assert time.monotonic() < deadline, f"no {text!r} within {timeout_s} s:\n{log.read_text()}"
        time.sleep(0.05)


def test_nodes_exit_0_without_a_traceback_on_two_sigints_or_sigterm(tmp_path: Path, kim209_dir: Path) -> None:
    maze = str(kim209_dir / "rand_env_1.png")
    # (signals, seconds between them): back to back, and the second one during the clean-up.
    plans = {
        "sigint_twice_at_once": ((signal.SIGINT, signal.SIGINT), 0.0),
        "sigint_twice_in_cleanup": ((signal.SIGINT, signal.SIGINT), 0.05),
        "sigterm": ((signal.SIGTERM,), 0.0),
        "sigint_then_sigterm": ((signal.SIGINT, signal.SIGTERM), 0.02),
    }
    nodes: dict[str, tuple[subprocess.Popen[bytes], Path, str]] = {}
    pair = domain_id()  # a simulator and its bug controller running an episode in lockstep
    sim_log, ctl_log = tmp_path / "pair_sim.log", tmp_path / "pair_ctl.log"
    sim_params = {"environment": maze, "lockstep": "true", "sensors": "ibug_24"}
    simulator = node_process("footbot_sim.nodes.simulator_node", sim_params, pair, sim_log)
    nodes["pair_sim"] = (simulator, sim_log, "")
    nodes["pair_ctl"] = (node_process("ibug_controller.nodes.ibug_node", {}, pair, ctl_log), ctl_log, "")
    for name in plans:
        log = tmp_path / f"{name}.log"
        params = {"environment": maze, "lockstep": "true"}
        nodes[name] = (node_process("footbot_sim.nodes.simulator_node", params, domain_id(), log), log, name)
    try:
        for name, (process, log, _) in nodes.items():
            ready = "bug controller ready" if name == "pair_ctl" else "environment 'rand_env_1'"
            _wait_for(log, ready, process)
        time.sleep(1.0)  # the pair steps its episode meanwhile
        for process, _, plan_name in nodes.values():
            signals, gap = plans[plan_name or "sigint_twice_at_once"]
            for k, signum in enumerate(signals):
                if k:
                    time.sleep(gap)
                process.send_signal(signum)
        codes = {}
        for name, (process, _, _) in nodes.items():
            try:
                codes[name] = process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                codes[name] = None
    finally:
        for process, _, _ in nodes.values():
            if process.poll() is None:
                process.kill()
                process.wait()
    for name, (_, log, _) in nodes.items():
        text = log.read_text(errors="replace")
        assert codes[name] == 0, f"{name}: exit status {codes[name]}\n{text}"
        assert "Traceback" not in text and "KeyboardInterrupt" not in text, f"{name}:\n{text}"
