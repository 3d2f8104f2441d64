"""ibug_controller node: I-Bug 2 (ibug_controller.IBugPolicy, n = 1) driving one robot.

Run the simulator with `sensors:=ibug_24` and `max_wheel_cm_s:=-1.0` (the bridge does not saturate).
Parameters: `robot_name`. Topics and synchronisation: footbot_sim.nodes.controller.
"""

from __future__ import annotations

from footbot_sim.nodes import common
from footbot_sim.nodes.controller import ControllerNode
from rclpy.node import Node

from ibug_controller.ibug import IBugPolicy


def make_ibug_controller() -> Node:
    node = ControllerNode("ibug_controller", IBugPolicy(), "ibug_24")
    node.get_logger().info("I-Bug 2 controller ready")
    return node


def main(argv: list[str] | None = None) -> int:
    return common.run_node(make_ibug_controller, argv)


if __name__ == "__main__":
    raise SystemExit(main())
