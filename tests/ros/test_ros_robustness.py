"""The simulator node survives bad input and a dead controller."""

from __future__ import annotations

import signal
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from rosutil import call, domain_id, simulator_and_controller, stop_nodes

pytestmark = pytest.mark.ros


def test_bad_messages_and_a_killed_controller_leave_the_simulator_running(
    tmp_path: Path, kim209_dir: Path, genomes_dir: Path
) -> None:
    import rclpy
    from footbot_sim.nodes.common import SENSOR_QOS
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from std_msgs.msg import Float64MultiArray

    from neatnav_interfaces.msg import EpisodeStatus
    from neatnav_interfaces.srv import LoadEnvironment, ResetEpisode

    domain = domain_id()
    sim, ctl, sim_log, ctl_log = simulator_and_controller(
        tmp_path, kim209_dir / "rand_env_1.png", genomes_dir / "bearing_neat_gru" / "g1", domain
    )
    rclpy.init(domain_id=domain)
    node = rclpy.create_node("robustness_probe")
    statuses: list[EpisodeStatus] = []
    node.create_subscription(EpisodeStatus, "bot0/status", statuses.append, SENSOR_QOS)
    wheels = node.create_publisher(Float64MultiArray, "bot0/wheel_speeds_cm_s", SENSOR_QOS)

    def spin_until(predicate: Callable[[], bool], timeout_s: float = 30.0) -> None:
        deadline = time.monotonic() + timeout_s
        while not predicate():
            assert time.monotonic() < deadline, f"timed out; sim log:\n{sim_log.read_text()}"
            _spin(node)

    try:
        spin_until(lambda: bool(statuses) and statuses[-1].tick >= 30, timeout_s=180.0)  # cold numba cache
        # Malformed commands: wrong length, NaN. They are rejected (no step) with a warning.
        wheels.publish(Float64MultiArray(data=[1.0, 2.0, 3.0]))
        wheels.publish(Float64MultiArray(data=[float("nan"), 0.0]))
        # A missing environment file is refused; the running episode is not touched.
        set_params = node.create_client(SetParameters, "/simulator/set_parameters")
        assert set_params.wait_for_service(timeout_sec=10.0)
        missing = str(tmp_path / "no_such_env.json")
        value = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=missing)
        request = SetParameters.Request(parameters=[Parameter(name="environment", value=value)])
        answer = _call(node, set_params, request)
        assert not answer.results[0].successful and "no such file" in answer.results[0].reason
        spin_until(lambda: sim_log.read_text().count("rejected message") >= 2)
        assert "rejected environment" in sim_log.read_text()
        # Kill the controller mid-episode: the simulator keeps running and serving.
        ticks_before_kill = statuses[-1].tick
        assert not statuses[-1].done
        ctl.send_signal(signal.SIGKILL)
        ctl.wait(timeout=10)
        time.sleep(1.0)
        assert sim.poll() is None
        stalled = statuses[-1].tick
        assert stalled >= ticks_before_kill
        wheels.publish(Float64MultiArray(data=[10.0, 10.0]))  # lockstep: one command, one tick
        spin_until(lambda: statuses[-1].tick == stalled + 1)
        reset = node.create_client(ResetEpisode, "bot0/reset_episode")
        assert call(node, reset, ResetEpisode.Request()).episode == 1  # type: ignore[attr-defined]
        spin_until(lambda: statuses[-1].episode == 1 and statuses[-1].tick == 0)
        # A valid environment: set the parameter, then load it (a new episode starts there).
        other = str(kim209_dir / "rand_env_2.png")
        value = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=other)
        request = SetParameters.Request(parameters=[Parameter(name="environment", value=value)])
        assert _call(node, set_params, request).results[0].successful
        load = node.create_client(LoadEnvironment, "bot0/load_environment")
        loaded = call(node, load, LoadEnvironment.Request())
        assert (loaded.success, loaded.env_name, loaded.episode) == (True, "rand_env_2", 2)  # type: ignore[attr-defined]
        spin_until(lambda: statuses[-1].env == "rand_env_2" and statuses[-1].episode == 2)
        # LoadEnvironment with a path: a broken file is refused, one line naming it; nothing changes.
        broken = tmp_path / "broken.json"
        broken.write_text('{"format": "neatnav-environment", "version": 1')
        refused = call(node, load, LoadEnvironment.Request(path=str(broken)))
        assert not refused.success and str(broken) in refused.message  # type: ignore[attr-defined]
        loaded = call(node, load, LoadEnvironment.Request(path=str(kim209_dir / "rand_env_5.png")))
        assert (loaded.success, loaded.env_name, loaded.episode) == (True, "rand_env_5", 3)  # type: ignore[attr-defined]
        spin_until(lambda: statuses[-1].env == "rand_env_5" and statuses[-1].episode == 3)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        assert stop_nodes(ctl, sim)[1] == 0  # a clean exit on SIGINT


def _spin(node: object) -> None:
    import rclpy

    rclpy.spin_once(node, timeout_sec=0.05)  # type: ignore[arg-type]


def _call(node: object, client: object, request: object) -> object:
    import rclpy

    future = client.call_async(request)  # type: ignore[attr-defined]
    rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)  # type: ignore[arg-type]
    assert future.done()
    return future.result()
