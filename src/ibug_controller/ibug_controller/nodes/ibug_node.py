"""ibug_controller node: I-Bug 2 (ibug_controller.IBugPolicy, n = 1) driving one robot.

Run the simulator with `sensors:=ibug_24` and `max_wheel_cm_s:=-1.0` (the bridge does not saturate).
The I-Bug controller thinks in its own twist units; their mapping to wheel speeds (ibug-facts §5,
wheel cm/s = (v -+ 0.07 w) / 0.029112741, `ibug_controller.ibug.twist_to_wheels`) happens here, inside
the controller, and the node publishes the result on `wheel_speeds_cm_s`, the original interface. The
simulator's `cmd_vel` is SI and knows nothing of I-Bug units. Parameters: `robot_name`, `sensor_source`
(defaults in footbot_sim/config/ibug_controller.yaml). Topics and synchronisation:
footbot_sim.nodes.controller.
"""

from __future__ import annotations

from typing import Any

from footbot_sim.nodes import common
from footbot_sim.nodes.controller import ControllerNode
from rclpy.node import Node

from ibug_controller.ibug import IBugPolicy


def _ibug_policy(node: Node) -> tuple[Any, str]:
    return IBugPolicy(), "ibug_24"


def make_ibug_controller() -> Node:
    """The controller node running IBugPolicy on the `ibug_24` sensor preset."""
    node = ControllerNode("ibug_controller", _ibug_policy)
    node.get_logger().info("I-Bug 2 controller ready")
    return node


def main(argv: list[str] | None = None) -> int:
    """`ros2 run ibug_controller ibug_node`: spin the node until shutdown; returns the exit status."""
    return common.run_node(make_ibug_controller, argv)


if __name__ == "__main__":
    raise SystemExit(main())
