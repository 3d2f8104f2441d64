"""ros2 launch evolution_manager episode.launch.py env:=/path/env.png controller:=genome genome:=/path/g1

One episode: the simulator plus a genome (or I-Bug: controller:=ibug) controller, as `neatnav launch` does,
in lockstep by default, from the same logic (evolution_manager.ros.launch: the controller's node, sensors,
wheel clamp and parameter file). It lives here, not in footbot_sim, because it composes the controller
packages. Parameters come from share/footbot_sim/config/*.yaml (simulator.yaml, genome_controller.yaml,
ibug_controller.yaml); the arguments below override them.
Arguments: env, controller (genome | ibug), genome, task_io (the genome's experiment), lockstep,
real_time_factor, robot_name, sensor_source.
"""

from pathlib import Path

from evolution_manager.ros.launch import IBUG, ControllerSpec, controller_config, controller_node
from footbot_sim.constants import MAX_WHEEL_CM_S
from footbot_sim.ros_config import SIMULATOR, config_file
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

ARGUMENTS = (
    ("env", None, "environment file (JSON or original PNG)"),
    ("controller", "genome", "genome | ibug"),
    ("genome", "", "genome file (original text or JSON)"),
    ("task_io", "bearing", "the genome's experiment (its controller I/O): bearing | no-bearing | ..."),
    ("lockstep", "true", "step once per command"),
    ("real_time_factor", "1.0", "when not lockstep"),
    ("robot_name", "bot0", "robot namespace"),
    ("sensor_source", "scan", "scan | status"),
)


def _nodes(context, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003, ANN202 - launch's callback signature
    value = {name: LaunchConfiguration(name).perform(context) for name, _, _ in ARGUMENTS}
    kind = value["controller"]
    if kind not in ("genome", IBUG):
        raise ValueError(f"controller:={kind}: expected genome or ibug")
    genome = ControllerSpec("genome", Path(value["genome"]), value["task_io"])
    spec = ControllerSpec(IBUG) if kind == IBUG else genome
    module, params = controller_node(spec, value["robot_name"], value["sensor_source"])
    simulator = {
        "environment": value["env"],
        "sensors": spec.sensors,
        "max_wheel_cm_s": -1.0 if kind == IBUG else MAX_WHEEL_CM_S,  # I-Bug's bridge does not saturate
        "lockstep": value["lockstep"].lower() == "true",
        "real_time_factor": float(value["real_time_factor"]),
        "robot_name": value["robot_name"],
    }
    package, executable = module.split(".")[0], module.rsplit(".", 1)[-1]  # pkg.nodes.<console script>
    return [
        Node(
            package="footbot_sim",
            executable="simulator_node",
            name="simulator",
            output="screen",
            parameters=[str(config_file(SIMULATOR)), simulator],
        ),
        Node(
            package=package,
            executable=executable,
            name="ibug_controller" if kind == IBUG else "genome_controller",
            output="screen",
            parameters=[str(config_file(controller_config(spec))), params],
        ),
    ]


def generate_launch_description() -> LaunchDescription:
    declared = [
        DeclareLaunchArgument(name, description=text)
        if default is None
        else DeclareLaunchArgument(name, default_value=default, description=text)
        for name, default, text in ARGUMENTS
    ]
    return LaunchDescription([*declared, OpaqueFunction(function=_nodes)])
