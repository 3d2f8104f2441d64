"""Issue 15 item 4: a lockstep recording holds every tick of the episode by construction (the simulator waits
for the recorder's acknowledgement of each tick), and the launcher reports ticks missing from the bag (per
topic) in its result JSON and as a warning, instead of saying nothing."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest
from evolution_manager.ros.bag import cdr_stamp_ns, read_bag
from evolution_manager.ros.episode_watcher import EpisodeWatcher
from rosutil import REPO, call, domain_id, neatnav, ros_env, simulator_and_controller, spin_until, stop_nodes

PER_TICK = ("/clock", "/tf", "/bot0/proximity", "/bot0/goal", "/bot0/odom", "/bot0/pose", "/bot0/status")
UNSTAMPED = ("/bot0/goal_range", "/bot0/goal_bearing", "/bot0/collision")
TICKS = 1100

# `neatnav launch` whose recorder is slow: EpisodeRecorder.write sleeps `delay_s` on every message, and at
# the `at`-th message it stalls (a disk that blocks, a recorder the OS stops) until the simulator, polled on
# its episode_status service, has run `ahead` ticks further (a recorder that does not hold it back loses
# ticks: the publishers keep 1000) or has stood still for 3 s (it waits for the recorder). The patch is
# made before the launcher imports the class, so its watcher writes through it.
SLOW_LAUNCH = """
import sys, time
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from evolution_manager.ros import bag
from neatnav_interfaces.srv import GetEpisodeStatus

at, ahead, delay_s = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
write = bag.EpisodeRecorder.write

def simulator_tick(executor, client):
    future = client.call_async(GetEpisodeStatus.Request())
    executor.spin_until_future_complete(future, timeout_sec=2.0)
    answer = future.result() if future.done() else None
    return int(answer.status.tick) if answer is not None and answer.available else None

def stall():
    context = Context()
    rclpy.init(context=context)
    node = rclpy.create_node("stall_probe", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    client = node.create_client(GetEpisodeStatus, "bot0/episode_status")
    try:
        assert client.wait_for_service(timeout_sec=30.0), "no episode_status service"
        first = last = simulator_tick(executor, client)
        started = since = time.monotonic()
        while time.monotonic() - since < 3.0 and time.monotonic() - started < 120.0:
            tick = simulator_tick(executor, client)
            if tick != last:
                last, since = tick, time.monotonic()
            if tick is not None and first is not None and tick >= first + ahead:
                break
            time.sleep(0.1)
        took = time.monotonic() - started
        print(f"slow recorder: stalled {took:.1f} s, simulator ticks {first} -> {last}", file=sys.stderr)
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)

def slow_write(self, *args, **kwargs):
    if self.message_count == at:
        stall()
    time.sleep(delay_s)
    write(self, *args, **kwargs)

bag.EpisodeRecorder.write = slow_write
from neatnav.cli import main
raise SystemExit(main(sys.argv[4:]))
"""


def launch_args(bag_path: Path, kim209_dir: Path, genomes_dir: Path) -> list[str]:
    return [
        "launch",
        "--env",
        str(kim209_dir / "rand_env_1.png"),
        "--controller",
        f"genome:{genomes_dir / 'bearing_neat_gru' / 'g1'}",
        "--lockstep",
        "--time-limit-ticks",
        str(TICKS),
        "--record",
        str(bag_path),
    ]


def check_complete(result: subprocess.CompletedProcess[str], bag_path: Path) -> None:
    """The episode ran to the tick limit, the launcher reports nothing lost, and the bag holds every tick."""
    assert result.returncode == 0, result.stderr[-2000:]
    report = json.loads(result.stdout.strip().splitlines()[-1])
    final = report["status"]["tick"]
    assert final == TICKS
    ticks: dict[str, set[int]] = {}
    counts: dict[str, int] = {}
    for message in read_bag(bag_path).messages:
        counts[message.topic] = counts.get(message.topic, 0) + 1
        stamp = cdr_stamp_ns(message.datatype, message.cdr)
        if stamp is not None:
            ticks.setdefault(message.topic, set()).add(round(stamp / 1e8))
    missing = {topic: len(set(range(final + 1)) - ticks.get(topic, set())) for topic in PER_TICK}
    assert missing == dict.fromkeys(PER_TICK, 0), missing
    for topic in UNSTAMPED:  # no stamp to check, but one message per tick (a resent frame adds one)
        assert counts.get(topic, 0) >= final + 1, (topic, counts.get(topic))
    assert report["dropped_ticks"] == {}
    assert "misses ticks" not in result.stderr


def test_missing_ticks_are_counted_per_topic() -> None:
    watcher = SimpleNamespace(ticks={"/bot0/pose": {0, 1, 2, 4}, "/bot0/odom": {0, 1, 2, 3, 4}})
    assert EpisodeWatcher.dropped_ticks(watcher, 4) == {"/bot0/pose": 1}  # type: ignore[arg-type]
    assert EpisodeWatcher.dropped_ticks(watcher, 3) == {"/bot0/pose": 1}  # type: ignore[arg-type]
    assert EpisodeWatcher.dropped_ticks(watcher, 2) == {}  # type: ignore[arg-type]


@pytest.mark.ros
def test_every_tick_of_a_lockstep_episode_is_in_the_bag(
    tmp_path: Path, kim209_dir: Path, genomes_dir: Path
) -> None:
    bag_path = tmp_path / "lock.mcap"
    result = neatnav(*launch_args(bag_path, kim209_dir, genomes_dir), domain=domain_id())
    check_complete(result, bag_path)


@pytest.mark.ros
def test_a_stalled_recorder_still_gets_every_tick(
    tmp_path: Path, kim209_dir: Path, genomes_dir: Path
) -> None:
    # A stall early in the episode: without waiting for the recorder the simulator runs 1050 ticks ahead
    # meanwhile and the publishers' 1000-message history overflows (ticks lost); waiting, it stands still
    # (the stall ends after 3 s, below recorder_timeout_s) and resumes where the recorder is.
    bag_path = tmp_path / "slow.mcap"
    result = subprocess.run(
        [
            sys.executable,
            "-c",
            SLOW_LAUNCH,
            "60",
            "1050",
            "0.0005",
            *launch_args(bag_path, kim209_dir, genomes_dir),
        ],
        env=ros_env(domain_id()),
        capture_output=True,
        text=True,
        timeout=400,
        cwd=REPO,
    )
    check_complete(result, bag_path)
    stalls = re.findall(r"slow recorder: stalled [0-9.]+ s, simulator ticks (\d+) -> (\d+)", result.stderr)
    assert len(stalls) == 1, result.stderr[-2000:]
    first, last = (int(t) for t in stalls[0])
    assert last - first <= 1, stalls  # the simulator waited for the stalled recorder


@pytest.mark.ros
def test_the_simulator_steps_only_on_the_recorders_acknowledgement(
    tmp_path: Path, kim209_dir: Path, genomes_dir: Path
) -> None:
    """wait_for_recorder itself: a recorder that takes every message at once but withholds its
    acknowledgement holds the simulator; silence past recorder_timeout_s and a recorder that leaves
    release it (with a warning), and a new acknowledgement makes it wait again."""
    import rclpy
    from footbot_sim.nodes.common import SENSOR_QOS
    from std_msgs.msg import Float64MultiArray, UInt32MultiArray

    from neatnav_interfaces.msg import EpisodeStatus
    from neatnav_interfaces.srv import ResetEpisode

    domain = domain_id()
    sim, ctl, sim_log, ctl_log = simulator_and_controller(
        tmp_path,
        kim209_dir / "rand_env_1.png",
        genomes_dir / "bearing_neat_gru" / "g1",
        domain,
        autostart="false",
        wait_for_recorder="true",
        recorder_timeout_s="3.0",
    )
    rclpy.init(domain_id=domain)
    node = rclpy.create_node("recorder_probe")
    ticks: list[int] = []
    commands: list[list[float]] = []
    node.create_subscription(EpisodeStatus, "bot0/status", lambda m: ticks.append(int(m.tick)), SENSOR_QOS)
    node.create_subscription(
        Float64MultiArray, "bot0/wheel_speeds_cm_s", lambda m: commands.append(list(m.data)), SENSOR_QOS
    )
    ack = node.create_publisher(UInt32MultiArray, "bot0/recorded_tick", SENSOR_QOS)

    def spin(seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.02)

    try:
        spin_until(node, lambda: ack.get_subscription_count() >= 1, 180.0, sim_log)  # cold numba cache
        spin_until(node, lambda: node.count_publishers("bot0/wheel_speeds_cm_s") >= 1, 180.0, ctl_log)
        # Our publisher sees the simulator's subscription; give the simulator's side of that match (it
        # owes acknowledgements only to a recorder it sees) time to complete on a loaded machine.
        spin(1.0)
        call(node, node.create_client(ResetEpisode, "bot0/reset_episode"), ResetEpisode.Request())
        spin_until(node, lambda: bool(ticks) and bool(commands), 30.0, sim_log)
        # The controller answered tick 0, the recorder has not: no step.
        spin(1.5)
        assert max(ticks) == 0, ticks
        # Each acknowledgement releases exactly one step.
        for tick in range(5):
            ack.publish(UInt32MultiArray(data=[0, tick]))
            spin_until(node, lambda t=tick: max(ticks) == t + 1, 30.0, sim_log)
            spin(0.1)
            assert max(ticks) == tick + 1, ticks
        # Withheld at tick 5: the frame is resent after 1 s, and after recorder_timeout_s the simulator
        # steps on without the recorder, saying so.
        spin(2.0)
        assert max(ticks) == 5 and ticks.count(5) >= 2, ticks
        spin_until(node, lambda: "no acknowledgement of tick 5" in sim_log.read_text(), 10.0, sim_log)
        spin_until(node, lambda: max(ticks) >= 20, 30.0, sim_log)
        # An acknowledgement turns waiting back on: the simulator holds again at the next frame.
        ack.publish(UInt32MultiArray(data=[0, max(ticks)]))
        spin_until(node, lambda: "waiting for it again" in sim_log.read_text(), 10.0, sim_log)
        spin(0.5)
        held = max(ticks)
        spin(1.5)
        assert max(ticks) == held, (held, max(ticks))
        # The recorder leaves: not waited for any more.
        node.destroy_publisher(ack)
        spin_until(node, lambda: max(ticks) >= held + 20, 30.0, sim_log)
        assert "the recorder left" in sim_log.read_text()
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        assert stop_nodes(ctl, sim)[1] == 0  # the simulator exits cleanly on SIGINT
