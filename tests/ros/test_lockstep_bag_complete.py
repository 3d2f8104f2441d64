"""Issue 15 item 4: a lockstep recording holds every tick of the episode, and the launcher reports ticks
missing from the bag (per topic) in its result JSON and as a warning, instead of saying nothing."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import pytest
from evolution_manager.ros.bag import cdr_stamp_ns, read_bag
from evolution_manager.ros.episode_watcher import EpisodeWatcher
from rosutil import domain_id, neatnav

PER_TICK = ("/clock", "/tf", "/bot0/proximity", "/bot0/goal", "/bot0/odom", "/bot0/pose", "/bot0/status")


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
    result = neatnav(
        "launch",
        "--env",
        str(kim209_dir / "rand_env_1.png"),
        "--controller",
        f"genome:{genomes_dir / 'bearing_neat_gru' / 'g1'}",
        "--lockstep",
        "--time-limit-ticks",
        "1100",
        "--record",
        str(bag_path),
        domain=domain_id(),
    )
    assert result.returncode == 0, result.stderr[-2000:]
    report = json.loads(result.stdout.strip().splitlines()[-1])
    final = report["status"]["tick"]
    assert final == 1100 and report["dropped_ticks"] == {}
    assert "misses ticks" not in result.stderr
    ticks: dict[str, set[int]] = {}
    for message in read_bag(bag_path).messages:
        stamp = cdr_stamp_ns(message.datatype, message.cdr)
        if stamp is not None:
            ticks.setdefault(message.topic, set()).add(round(stamp / 1e8))
    for topic in PER_TICK:
        assert ticks[topic] == set(range(final + 1)), topic
