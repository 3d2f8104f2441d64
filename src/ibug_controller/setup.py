"""ament_python package ibug_controller; all metadata is declared in setup.cfg."""

from setuptools import setup

setup()
