"""neatgru_controller genome controller node: one genome (original text or JSON) driving one robot.

Parameters (defaults in footbot_sim/config/genome_controller.yaml): `genome` (file, required), `task_io`
("bearing" = EVOLVED_12 rays + range + bearing, or "no-bearing" = bias + range only), `robot_name`,
`sensor_source`. Topics and synchronisation: footbot_sim.nodes.controller.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from footbot_sim.nodes import common
from footbot_sim.nodes.controller import ControllerNode
from rclpy.node import Node

from neatgru_controller.formats import load_genome
from neatgru_controller.policy import GenomePolicy
from neatgru_controller.task_io import EXPERIMENTS, TASK_IOS


def genome_policy(node: Node) -> tuple[Any, str]:
    """The policy of the node's `genome` / `task_io` parameters (checked; errors name the parameter)."""
    path = str(node.declare_parameter("genome", "").value)
    task_io = str(node.declare_parameter("task_io", "bearing").value)
    if not path:
        raise ValueError("parameter 'genome': a genome file is required")
    if not Path(path).is_file():
        raise FileNotFoundError(f"parameter 'genome': {path}: no such file")
    if task_io not in TASK_IOS:
        expected = ", ".join(EXPERIMENTS)
        raise ValueError(f"parameter 'task_io': expected one of {expected}, got {task_io!r}")
    policy = GenomePolicy.from_genomes([load_genome(path)], np.zeros(1, dtype=np.int32), task_io)
    node.get_logger().info(f"genome {path} ({task_io})")
    return policy, TASK_IOS[task_io].sensors


def make_genome_controller() -> Node:
    """The controller node running the `genome` parameter's GenomePolicy."""
    return ControllerNode("genome_controller", genome_policy)


def main(argv: list[str] | None = None) -> int:
    """`ros2 run neatgru_controller genome_controller_node`: spin until shutdown; returns the exit status."""
    return common.run_node(make_genome_controller, argv)


if __name__ == "__main__":
    raise SystemExit(main())
