"""ament_python package footbot_sim; all metadata is declared in setup.cfg."""

from setuptools import setup

setup()
