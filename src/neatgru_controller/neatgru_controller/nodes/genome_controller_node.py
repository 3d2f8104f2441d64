"""neatgru_controller genome controller node: one genome (original text or JSON) driving one robot.

Parameters: `genome` (file, required), `task_io` ("bearing" = EVOLVED_12 rays + range + bearing, or
"no-bearing" = bias + range only), `robot_name`. Topics and synchronisation: footbot_sim.nodes.controller.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from footbot_sim.nodes import common
from footbot_sim.nodes.controller import ControllerNode
from rclpy.node import Node

from neatgru_controller.formats import load_genome
from neatgru_controller.policy import GenomePolicy

SENSORS_FOR_TASK = {"bearing": "evolved_12", "no-bearing": "range_only"}


def make_genome_controller() -> Node:
    probe = Node("genome_controller_params")  # read parameters before the policy exists
    path = str(probe.declare_parameter("genome", "").value)
    task_io = str(probe.declare_parameter("task_io", "bearing").value)
    probe.destroy_node()
    if not path:
        raise ValueError("parameter 'genome': a genome file is required")
    if not Path(path).is_file():
        raise FileNotFoundError(f"parameter 'genome': {path}: no such file")
    if task_io not in SENSORS_FOR_TASK:
        expected = ", ".join(SENSORS_FOR_TASK)
        raise ValueError(f"parameter 'task_io': expected one of {expected}, got {task_io!r}")
    policy = GenomePolicy.from_genomes([load_genome(path)], np.zeros(1, dtype=np.int32), task_io)
    node = ControllerNode("genome_controller", policy, SENSORS_FOR_TASK[task_io])
    node.declare_parameter("genome", path)
    node.declare_parameter("task_io", task_io)
    node.get_logger().info(f"genome {path} ({task_io})")
    return node


def main(argv: list[str] | None = None) -> int:
    return common.run_node(make_genome_controller, argv)


if __name__ == "__main__":
    raise SystemExit(main())
