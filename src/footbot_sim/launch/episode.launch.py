"""ros2 launch footbot_sim episode.launch.py env:=/path/env.png controller:=genome genome:=/path/g1

One episode: the simulator plus a genome (or I-Bug: controller:=ibug) controller, as `neatnav launch` does,
in lockstep by default. Parameters come from share/footbot_sim/config/*.yaml (simulator.yaml,
genome_controller.yaml, ibug_controller.yaml); the arguments below override them.
Arguments: env, controller (genome | ibug), genome, task_io, lockstep, real_time_factor, robot_name,
sensor_source.
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import LaunchConfigurationEquals
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node
from neatgru_controller.task_io import TASK_IOS


def generate_launch_description() -> LaunchDescription:
    config = Path(get_package_share_directory("footbot_sim")) / "config"
    arg = LaunchConfiguration
    ibug = LaunchConfigurationEquals("controller", "ibug")
    # The genome's sensors and wheel clamp are those of its experiment's I/O (neatgru_controller.task_io).
    genome_sensors = repr({name: io.sensors for name, io in TASK_IOS.items()})
    genome_clamp = repr({name: io.max_wheel_cm_s for name, io in TASK_IOS.items()})
    sensors = PythonExpression(
        ["'ibug_24' if '", arg("controller"), "' == 'ibug' else ", genome_sensors, "['", arg("task_io"), "']"]
    )
    clamp = PythonExpression(
        ["-1.0 if '", arg("controller"), "' == 'ibug' else ", genome_clamp, "['", arg("task_io"), "']"]
    )
    robot = {"robot_name": arg("robot_name"), "sensor_source": arg("sensor_source")}
    return LaunchDescription(
        [
            DeclareLaunchArgument("env", description="environment file (JSON or original PNG)"),
            DeclareLaunchArgument("controller", default_value="genome", description="genome | ibug"),
            DeclareLaunchArgument(
                "genome", default_value="", description="genome file (original text or JSON)"
            ),
            DeclareLaunchArgument("task_io", default_value="bearing", description="bearing | no-bearing"),
            DeclareLaunchArgument("lockstep", default_value="true", description="step once per command"),
            DeclareLaunchArgument("real_time_factor", default_value="1.0", description="when not lockstep"),
            DeclareLaunchArgument("robot_name", default_value="bot0"),
            DeclareLaunchArgument("sensor_source", default_value="scan", description="scan | status"),
            Node(
                package="footbot_sim",
                executable="simulator_node",
                name="simulator",
                output="screen",
                parameters=[
                    str(config / "simulator.yaml"),
                    {
                        "environment": arg("env"),
                        "sensors": sensors,
                        "max_wheel_cm_s": clamp,
                        "lockstep": arg("lockstep"),
                        "real_time_factor": arg("real_time_factor"),
                        "robot_name": arg("robot_name"),
                    },
                ],
            ),
            Node(
                package="neatgru_controller",
                executable="genome_controller_node",
                name="genome_controller",
                output="screen",
                condition=LaunchConfigurationEquals("controller", "genome"),
                parameters=[
                    str(config / "genome_controller.yaml"),
                    {"genome": arg("genome"), "task_io": arg("task_io"), **robot},
                ],
            ),
            Node(
                package="ibug_controller",
                executable="ibug_node",
                name="ibug_controller",
                output="screen",
                condition=ibug,
                parameters=[str(config / "ibug_controller.yaml"), robot],
            ),
        ]
    )
