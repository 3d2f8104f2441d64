"""ros2 launch footbot_sim episode.launch.py env:=/path/env.png controller:=genome genome:=/path/g1

One episode: the simulator plus a genome (or I-Bug: controller:=ibug) controller, as `neatnav launch` does.
Arguments: env, controller (genome | ibug), genome, task_io, lockstep, real_time_factor, robot_name.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, LaunchConfigurationEquals
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node


def generate_launch_description() -> LaunchDescription:
    arg = LaunchConfiguration
    ibug = LaunchConfigurationEquals("controller", "ibug")
    sensors = PythonExpression(["'ibug_24' if '", arg("controller"), "' == 'ibug' else 'evolved_12'"])
    clamp = PythonExpression(["-1.0 if '", arg("controller"), "' == 'ibug' else 34.35"])
    return LaunchDescription([
        DeclareLaunchArgument("env", description="environment file (JSON or original PNG)"),
        DeclareLaunchArgument("controller", default_value="genome", description="genome | ibug"),
        DeclareLaunchArgument("genome", default_value="", description="genome file (original text or JSON)"),
        DeclareLaunchArgument("task_io", default_value="bearing", description="bearing | no-bearing"),
        DeclareLaunchArgument("lockstep", default_value="true"),
        DeclareLaunchArgument("real_time_factor", default_value="1.0"),
        DeclareLaunchArgument("robot_name", default_value="bot0"),
        Node(package="footbot_sim", executable="simulator_node", name="simulator", output="screen",
             parameters=[{"environment": arg("env"), "sensors": sensors, "max_wheel_cm_s": clamp,
                          "lockstep": arg("lockstep"), "real_time_factor": arg("real_time_factor"),
                          "robot_name": arg("robot_name"), "min_subscribers": 1}]),
        Node(package="neatgru_controller", executable="genome_controller_node", output="screen",
             condition=IfCondition(PythonExpression(["'", arg("controller"), "' == 'genome'"])),
             parameters=[{"genome": arg("genome"), "task_io": arg("task_io"),
                          "robot_name": arg("robot_name")}]),
        Node(package="ibug_controller", executable="ibug_node", output="screen", condition=ibug,
             parameters=[{"robot_name": arg("robot_name")}]),
    ])
