"""Draw a recorded episode bag: the trajectory from the `pose` topic over the bag's own environment.

The trajectory is the recorded `pose` topic (one pose per tick; a frame resent to a late listener counts
once); the environment comes from the bag itself (attachment, else the recorded path).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from footbot_sim.ros_msgs import status_to_dict

from evolution_manager.ros.bag import EpisodeBag, environment_from_bag, read_bag


def bag_trajectory(bag: EpisodeBag) -> np.ndarray:
    """float64 [T, 2]: (x, y) per tick of the recorded episode, in tick order."""
    by_tick: dict[int, tuple[float, float]] = {}
    for item in bag.topic("pose"):
        stamp = item.message.header.stamp
        tick = int(round((stamp.sec * 1_000_000_000 + stamp.nanosec) / 100_000_000))
        by_tick.setdefault(tick, (float(item.message.pose.position.x), float(item.message.pose.position.y)))
    if not by_tick:
        raise ValueError(f"{bag.path}: no messages on a 'pose' topic, nothing to draw")
    return np.array([by_tick[t] for t in sorted(by_tick)], dtype=np.float64)


def final_status(bag: EpisodeBag) -> dict[str, object] | None:
    """The last recorded neatnav_interfaces/msg/EpisodeStatus, as plain values."""
    statuses = bag.topic("status")
    return status_to_dict(statuses[-1].message) if statuses else None


def render(bag_path: Path, out_png: Path) -> Path:
    """Draw the bag's trajectory over its environment into `out_png` (returns its path)."""
    from footbot_sim.render import save_environment_png

    bag = read_bag(bag_path)
    env = environment_from_bag(bag)
    xy = bag_trajectory(bag)
    status = final_status(bag) or {}
    label = "killed mid-episode" if bag.truncated else ("success" if status.get("success") else "failure")
    title = f"{env.name}: {len(xy) - 1} ticks, {label}"
    out_png.parent.mkdir(parents=True, exist_ok=True)
    return save_environment_png(env, out_png, [xy], title=title, failed=not bool(status.get("success")))
