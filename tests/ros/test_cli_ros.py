"""The ROS commands as a user meets them: `neatnav launch --params-file` hands the user's parameter YAML to
the nodes, `neatnav replay --publish` says where it publishes before it does, then how far it is."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from rosutil import REPO, domain_id, neatnav, ros_env, spin_until

pytestmark = pytest.mark.ros


def test_launch_passes_the_users_params_file_to_the_nodes(
    tmp_path: Path, kim209_dir: Path, genomes_dir: Path
) -> None:
    params = tmp_path / "my_params.yaml"
    # A 50 m goal radius: the episode ends at its first tick, which only this file can have asked for.
    params.write_text("simulator:\n  ros__parameters:\n    success_radius_m: 50.0\n")
    genome = genomes_dir / "bearing_neat_gru" / "g1"
    common = ["launch", "--env", str(kim209_dir / "rand_env_1.png"), "--genome", str(genome)]
    common += ["--time-limit-s", "30", "--timeout-s", "120", "--log-dir", str(tmp_path / "logs")]
    done = neatnav(*common, "--params-file", str(params), domain=domain_id())
    assert done.returncode == 0, done.stderr + done.stdout
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["status"]["success"] is True and report["status"]["tick"] <= 2, report["status"]
    assert report["exit_codes"] == {"simulator": 0, "controller": 0}
    assert "deprecated" not in done.stderr
    # a file that is no ROS 2 parameter file stops before any node starts, in one line
    bad = tmp_path / "bad.yaml"
    bad.write_text("success_radius_m: 50.0\n")
    more = ["--params-file", str(bad), "--log-dir", str(tmp_path / "bad_logs")]
    done = neatnav(*common, *more, domain=domain_id(), timeout=60)
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert done.stderr.strip().splitlines()[-1] == (
        f"neatnav launch: error: --params-file: {bad}: 'success_radius_m' has no 'ros__parameters' mapping"
    )
    assert not (tmp_path / "bad_logs" / "simulator.log").exists()  # no node was started


def _write_bag(path: Path, ticks: int) -> None:
    from builtin_interfaces.msg import Time
    from evolution_manager.ros.bag import EpisodeRecorder
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String

    with EpisodeRecorder(path, metadata={"env_name": "demo"}) as bag:
        for tick in range(ticks):
            at = tick * 100_000_000  # 0.1 s of sim time per tick
            clock = Clock(clock=Time(sec=at // 10**9, nanosec=at % 10**9))
            bag.write("/clock", "rosgraph_msgs/msg/Clock", serialize_message(clock), at)
            bag.write("/bot0/status", "std_msgs/msg/String", serialize_message(String(data=str(tick))), at)


def test_replay_publish_announces_domain_topics_and_clock_then_progress(tmp_path: Path) -> None:
    import rclpy
    from footbot_sim.nodes.common import SENSOR_QOS
    from std_msgs.msg import String

    path = tmp_path / "ep.mcap"
    _write_bag(path, 10)
    domain = domain_id()
    command = [sys.executable, "-m", "neatnav.cli", "replay", str(path), "--publish", "--rate", "4"]
    player = subprocess.Popen(
        command, env=ros_env(domain), cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    rclpy.init(domain_id=domain)
    node = rclpy.create_node("replay_announce_probe")
    heard: list[str] = []
    node.create_subscription(String, "/bot0/status", lambda m: heard.append(m.data), SENSOR_QOS)
    try:
        spin_until(node, lambda: player.poll() is not None, timeout_s=60)  # listening until it is done
        out, err = player.communicate(timeout=30)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        if player.poll() is None:
            player.kill()
    assert player.returncode == 0, err
    lines = err.strip().splitlines()
    assert lines[:4] == [
        f"neatnav replay: ROS_DOMAIN_ID={domain} (attach with: export ROS_DOMAIN_ID={domain} "
        "ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST)",
        "  topics:   /bot0/status /clock",
        "  clock:    sim time: the bag's /clock is republished (run listeners with use_sim_time:=true); "
        "pace 4 x the recorded sim time",
        "  waiting up to 10 s for a subscriber, then publishing",
    ], err
    assert lines[4] == "sent      0 / 20 messages  bag time     0.0 s"
    assert lines[-1] == "sent     20 / 20 messages  bag time     0.9 s"
    assert out.strip() == f"published 20 messages from {path} on ROS_DOMAIN_ID {domain}"
    assert heard == [str(t) for t in range(10)]
