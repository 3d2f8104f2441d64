"""Simulator + controller nodes in separate processes over DDS (lockstep) against the in-process run."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from rosutil import bag_trajectory, domain_id, neatnav

pytestmark = pytest.mark.ros


class Float32Scan:
    """The policy fed what a LaserScan carries: float32 ranges from the robot centre, read back."""

    def __init__(self, policy: object, origin_radius_m: float) -> None:
        self.policy = policy
        self.origin_radius_m = origin_radius_m

    def reset(self, n: int) -> object:
        return self.policy.reset(n)  # type: ignore[attr-defined]

    def act(self, pstate: object, obs: object) -> tuple[object, np.ndarray]:
        from footbot_sim.ros_msgs import proximity_to_ranges, ranges_to_proximity

        r0 = self.origin_radius_m
        seen = np.array([ranges_to_proximity(proximity_to_ranges(row, r0), r0) for row in obs.proximity])  # type: ignore[attr-defined]
        seen = seen.reshape(obs.proximity.shape)  # type: ignore[attr-defined]
        return self.policy.act(pstate, obs._replace(proximity=seen))  # type: ignore[attr-defined]


def in_process(
    env_path: Path, controller: str, genome: Path | None = None, float32_scan: bool = False
) -> tuple[bool, int, np.ndarray]:
    from footbot_sim.engine import EpisodeParams
    from footbot_sim.environment import load_environment
    from footbot_sim.episode import run_episodes
    from footbot_sim.sensors import EVOLVED_12, IBUG_24
    from footbot_sim.world import WorldBatch

    worlds = WorldBatch.from_environments([load_environment(env_path)])
    if controller == "ibug":
        from ibug_controller.ibug import IBugPolicy

        policy, sensors, params = IBugPolicy(), IBUG_24, EpisodeParams(max_wheel_cm_s=None)
    else:
        from neatgru_controller.formats import load_genome
        from neatgru_controller.policy import GenomePolicy

        assert genome is not None
        policy = GenomePolicy.from_genomes([load_genome(genome)], np.zeros(1, dtype=np.int32), "bearing")
        sensors, params = EVOLVED_12, EpisodeParams()
    if float32_scan:
        policy = Float32Scan(policy, sensors.ray_origin_radius_m)
    one = np.zeros(1, dtype=np.int32)
    result = run_episodes(worlds, sensors, params, policy, one, record_trajectories=True)
    assert result.trajectories is not None
    return bool(result.success[0]), int(result.steps[0]), result.trajectories[0]


def run_launch(
    tmp_path: Path, env_path: Path, controller: str, scans: frozenset[str] = frozenset({"/bot0/proximity"})
) -> tuple[dict, np.ndarray]:
    bag = tmp_path / "episode.mcap"
    done = neatnav(
        "launch",
        "--env",
        str(env_path),
        "--controller",
        controller,
        "--lockstep",
        "--record",
        str(bag),
        "--log-dir",
        str(tmp_path / "logs"),
        "--timeout",
        "90",
        domain=domain_id(),
    )
    assert done.returncode == 0, done.stderr + done.stdout
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["exit_codes"] == {"simulator": 0, "controller": 0}  # stopped cleanly by SIGINT
    # What a user needs to attach ROS tools, then the progress, on stderr.
    assert f"ROS_DOMAIN_ID={report['domain_id']}" in done.stderr and "/bot0/status" in done.stderr
    assert f"tick {report['status']['tick']:5d}" in done.stderr and "distance to goal" in done.stderr
    assert_standard_readers_decode(bag, report, scans)
    return report, bag_trajectory(bag)


def assert_standard_readers_decode(bag: Path, report: dict, scans: frozenset[str]) -> None:
    """Two independent readers (mcap-ros2-support, rosbags) decode every message; the bag's time range is
    the episode's sim duration, and it holds the ROS tooling topics (tf, clock, map)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    with bag.open("rb") as stream:
        decoded = list(make_reader(stream, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
    assert len(decoded) == report["recorded_messages"]
    topics = {m.channel.topic for m in decoded}
    assert topics >= {
        "/clock",
        "/tf",
        "/tf_static",
        "/map",
        "/bot0/goal_range",
        "/bot0/goal_bearing",
        "/bot0/goal",
        "/bot0/odom",
        "/bot0/pose",
        "/bot0/collision",
        "/bot0/status",
        "/bot0/wheel_speeds_cm_s",
        *scans,
    }
    assert all("offered_qos_profiles" in m.channel.metadata for m in decoded)
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        count = sum(
            1
            for connection, _, raw in reader.messages()
            if reader.deserialize(raw, connection.msgtype) is not None
        )
        latched = {
            c.topic
            for c in reader.connections
            if c.ext.offered_qos_profiles[0].durability.name == "TRANSIENT_LOCAL"
        }
        # Log time is sim time: tick 0 (t = 0, the reset) to the final tick's 0.1 s stamp.
        start, end = reader.start_time, reader.end_time - 1  # rosbags' end time is exclusive
    assert count == report["recorded_messages"] and latched == {"/tf_static", "/map"}
    assert (start, end) == (0, report["status"]["tick"] * 100_000_000)


def assert_same_episode(
    report: dict,
    xy: np.ndarray,
    expected: tuple[bool, int, np.ndarray],
    quantized: tuple[bool, int, np.ndarray],
) -> None:
    success, steps, trajectory = expected
    status = report["status"]
    assert status["done"] and status["success"] == success
    assert abs(status["tick"] - steps) <= 5
    assert np.abs(xy[: min(len(xy), len(trajectory))] - trajectory[: len(xy)]).max() < 0.25
    # LaserScan ranges are float32, the only difference: against that rounding the run is bit-exact,
    # and the bag holds the start plus one pose per tick, nothing lost.
    assert quantized[1] == status["tick"] and xy.shape == quantized[2].shape
    assert np.array_equal(xy, quantized[2])


def test_genome_episode_over_dds_matches_in_process(
    tmp_path: Path, kim209_dir: Path, genomes_dir: Path
) -> None:
    env_path, genome = kim209_dir / "rand_env_32.png", genomes_dir / "bearing_neat_gru" / "g2"
    expected = in_process(env_path, "genome", genome)
    assert expected[0], "fixture choice: g2 reaches the goal in rand_env_32"
    report, xy = run_launch(tmp_path, env_path, f"genome:{genome}")
    assert_same_episode(report, xy, expected, in_process(env_path, "genome", genome, float32_scan=True))


def test_ibug_episode_over_dds_matches_in_process(tmp_path: Path, kim209_dir: Path) -> None:
    env_path = kim209_dir / "rand_env_3.png"
    expected = in_process(env_path, "ibug")
    assert expected[0]
    ring_and_wedge = frozenset({"/bot0/proximity/ring", "/bot0/proximity/wedge"})  # the uneven I-Bug beams
    report, xy = run_launch(tmp_path, env_path, "ibug", ring_and_wedge)
    assert_same_episode(report, xy, expected, in_process(env_path, "ibug", float32_scan=True))


def test_status_only_controller_is_bit_exact(tmp_path: Path, kim209_dir: Path, genomes_dir: Path) -> None:
    """sensor_source=status: proximity travels as float64 (CDR), so the DDS run equals the in-process run.

    No pace option: lockstep is the default."""
    env_path, genome = kim209_dir / "rand_env_32.png", genomes_dir / "bearing_neat_gru" / "g2"
    bag = tmp_path / "episode.mcap"
    done = neatnav(
        "launch",
        "--env",
        str(env_path),
        "--controller",
        f"genome:{genome}",
        "--sensor-source",
        "status",
        "--record",
        str(bag),
        "--timeout",
        "90",
        domain=domain_id(),
    )
    assert done.returncode == 0, done.stderr + done.stdout
    success, steps, trajectory = in_process(env_path, "genome", genome)
    report = json.loads(done.stdout.strip().splitlines()[-1])
    status = report["status"]
    assert report["lockstep"] and (status["success"], status["tick"]) == (success, steps)
    assert np.array_equal(bag_trajectory(bag), trajectory)
