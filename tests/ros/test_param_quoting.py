"""Issue 15 item 14: paths reach ROS nodes as typed string parameters. Unquoted, a path with " #" was
cut, one with ": " broke the YAML, and a genome file named `1` became an integer."""

from __future__ import annotations

import pytest
import rclpy
from evolution_manager.ros.processes import ros_param_text
from rclpy.context import Context
from rclpy.node import Node


@pytest.mark.parametrize(
    "value", ["1", "/runs/a #1/best.genome", "/data/x: y/env.png", "it's here.json", "true", "", "3.5"]
)
def test_string_parameters_arrive_as_the_same_string(value: str) -> None:
    context = Context()
    rclpy.init(context=context, args=["--ros-args", "-p", f"path:={ros_param_text(value)}"])
    try:
        node = Node("quoting", context=context, automatically_declare_parameters_from_overrides=True)
        got = node.get_parameter("path").value
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    assert got == value and isinstance(got, str)


def test_other_types_stay_typed() -> None:
    assert [ros_param_text(v) for v in (True, False, 3, 34.35)] == ["true", "false", "3", "34.35"]
