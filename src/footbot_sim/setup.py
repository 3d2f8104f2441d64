"""ament_python package footbot_sim; also pip-installable into the project's venv."""

import os

from setuptools import find_packages, setup

PACKAGE = "footbot_sim"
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
    install_requires=["numpy", "numba", "pymunk", "pillow"],
    zip_safe=False,
    description=(
        "Foot-bot simulator: environments, A*, batched engine, pymunk reference engine, simulator node"
    ),
    license="MIT",
    entry_points={
        "console_scripts": [
            "simulator_node = footbot_sim.nodes.simulator_node:main",
        ]
    },
)
