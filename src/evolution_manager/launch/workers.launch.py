"""ros2 launch evolution_manager workers.launch.py workers:=2

The distributed evaluation back end: the evolution manager node plus N sim_worker_node processes (start more
workers on other hosts with the same ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _workers(context, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003, ANN202 - launch's callback signature
    count = int(LaunchConfiguration("workers").perform(context))
    return [
        Node(
            package="evolution_manager",
            executable="sim_worker_node",
            name=f"sim_worker_{k}",
            parameters=[{"worker_name": f"worker_{k}"}],
            output="screen",
        )
        for k in range(count)
    ]


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription(
        [
            DeclareLaunchArgument("workers", default_value="2", description="sim_worker_node processes"),
            Node(
                package="evolution_manager",
                executable="manager_node",
                name="evolution_manager",
                output="screen",
                parameters=[{"workers": LaunchConfiguration("workers"), "spawn_workers": False}],
            ),
            OpaqueFunction(function=_workers),
        ]
    )
