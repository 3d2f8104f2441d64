"""ament_python package evolution_manager; all metadata is declared in setup.cfg."""

from setuptools import setup

setup()
