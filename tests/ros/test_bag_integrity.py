"""Issue 15 item 8: the bag reader checks MCAP chunk CRCs. One flipped byte in a recorded pose used to
draw x = -101 m with exit code 0; now the corrupt chunk is refused, naming the file and its offset."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest
from evolution_manager.ros.bag import BagError, EpisodeRecorder, read_bag
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message


def _write(path: Path, ticks: int) -> None:
    # Small chunks: several per bag, so a corrupt one sits between good ones.
    with EpisodeRecorder(path, metadata={"env_name": "demo"}, chunk_bytes=2048) as bag:
        for tick in range(ticks):
            odom = Odometry()
            odom.pose.pose.position.x = tick * 0.25 + 1000.0
            bag.write("/bot0/odom", "nav_msgs/msg/Odometry", serialize_message(odom), tick)


def test_a_flipped_byte_in_a_pose_is_refused_with_the_offset(tmp_path: Path) -> None:
    path = tmp_path / "ep.mcap"
    _write(path, 200)
    assert [m.message.pose.pose.position.x for m in read_bag(path).topic("odom")][:2] == [1000.0, 1000.25]
    data = bytearray(path.read_bytes())
    at = data.index(struct.pack("<d", 150 * 0.25 + 1000.0))  # the pose of tick 150, inside a chunk
    data[at + 7] ^= 0x80  # flip the sign bit: x = -1037.5
    path.write_bytes(bytes(data))
    with pytest.raises(BagError, match=r"ep.mcap: chunk at byte \d+: CRC mismatch") as info:
        read_bag(path)
    assert "\n" not in str(info.value)
    offset = int(str(info.value).split("chunk at byte ")[1].split(":")[0])
    assert offset < at < offset + 4096


def test_a_bag_cut_short_by_a_kill_still_reads_its_whole_chunks(tmp_path: Path) -> None:
    path = tmp_path / "ep.mcap"
    _write(path, 200)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])  # what SIGKILL of the recorder leaves
    bag = read_bag(path)
    xs = [m.message.pose.pose.position.x for m in bag.topic("odom")]
    assert bag.truncated and 0 < len(xs) < 200
    assert xs == [t * 0.25 + 1000.0 for t in range(len(xs))]
