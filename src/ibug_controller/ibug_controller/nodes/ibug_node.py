"""ibug_controller node: I-Bug 2 (ibug_controller.IBugPolicy, n = 1) or a bug of the zoo, driving one robot.

Run the simulator with `sensors:=ibug_24` and `max_wheel_cm_s:=-1.0` (the bridge does not saturate).
The bug controllers think in their own twist units; their mapping to wheel speeds (ibug-facts §5,
wheel cm/s = (v -+ 0.07 w) / 0.029112741, `ibug_controller.ibug.twist_to_wheels`) happens here, inside
the controller, and the node publishes the result on `wheel_speeds_cm_s`, the original interface. The
simulator's `cmd_vel` is SI and knows nothing of I-Bug units. Parameters: `robot_name`, `sensor_source`
(defaults in footbot_sim/config/ibug_controller.yaml), `algorithm` (ibug2, the default, or one of
wf, com, com1, bug2, alg1, alg2: ibug_controller.bugs; e.g. `-p algorithm:=alg2`) and `seed` (the noise
seed; the zoo's algorithms run noise free here). Topics and synchronisation:
footbot_sim.nodes.controller.
"""

from __future__ import annotations

from typing import Any

from footbot_sim.nodes import common
from footbot_sim.nodes.controller import ControllerNode
from rclpy.node import Node

from ibug_controller.ibug import IBugPolicy

DEFAULT_ALGORITHM = "ibug2"


def bug_policy(algorithm: str, seed: int = 0, robot: str = "bot0") -> Any:
    """The policy of `algorithm` for one robot: IBugPolicy for ibug2, else the zoo's BugPolicy."""
    if algorithm == DEFAULT_ALGORITHM:
        return IBugPolicy()
    from ibug_controller.bugs.policy import BugPolicy, algorithm_id, robot_seed

    algorithm_id(algorithm)  # ValueError naming the choices
    return BugPolicy(algorithm, seeds=[robot_seed(seed, robot)])


def _ibug_policy(node: Node) -> tuple[Any, str]:
    algorithm = str(node.declare_parameter("algorithm", DEFAULT_ALGORITHM).value)
    seed = int(node.declare_parameter("seed", 0).value)
    robot = str(node.get_parameter("robot_name").value)
    try:
        policy = bug_policy(algorithm, seed, robot)
    except ValueError as exc:
        raise ValueError(f"parameter 'algorithm': {exc}") from None
    node.get_logger().info(f"bug algorithm {algorithm}")
    return policy, "ibug_24"


def make_ibug_controller() -> Node:
    """The controller node running IBugPolicy (or the `algorithm` parameter's bug) on `ibug_24`."""
    node = ControllerNode("ibug_controller", _ibug_policy)
    node.get_logger().info("bug controller ready")
    return node


def main(argv: list[str] | None = None) -> int:
    """`ros2 run ibug_controller ibug_node`: spin the node until shutdown; returns the exit status."""
    return common.run_node(make_ibug_controller, argv)


if __name__ == "__main__":
    raise SystemExit(main())
