"""ament_python package ibug_controller; also pip-installable into the project's venv."""

import os

from setuptools import find_packages, setup

PACKAGE = "ibug_controller"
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
    install_requires=["footbot_sim"],
    zip_safe=False,
    description=(
        "I-Bug 2 baseline controller and its reusable wall follower, as a batched policy and a ROS node"
    ),
    license="MIT",
    entry_points={
        "console_scripts": [
            "ibug_node = ibug_controller.nodes.ibug_node:main",
        ]
    },
)
