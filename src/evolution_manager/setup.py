"""ament_python package evolution_manager; also pip-installable into the project's venv."""

import os

from setuptools import find_packages, setup

PACKAGE = "evolution_manager"
# ros2 launch files, installed into share/<package>/launch for colcon builds.
LAUNCH_FILES = (
    sorted(os.path.join("launch", f) for f in os.listdir("launch")) if os.path.isdir("launch") else []
)

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "tests"]),
    package_data={PACKAGE: ["data/*", "config/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/launch", LAUNCH_FILES),
    ],
    install_requires=[
        "footbot_sim", "ibug_controller", "neatgru_controller",
        "mcap", "mcap-ros2-support", "matplotlib", "tomli-w",
    ],
    zip_safe=False,
    description=(
        "Evolution manager: tasks, fitness, evaluators, run loop, campaigns, reports, MCAP, neatnav CLI"
    ),
    license="MIT",
    entry_points={
        "console_scripts": [
            "neatnav = evolution_manager.cli:main",
            "manager_node = evolution_manager.nodes.manager_node:main",
            "sim_worker_node = evolution_manager.nodes.sim_worker_node:main",
        ]
    },
)
