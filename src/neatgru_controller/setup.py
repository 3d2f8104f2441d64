"""ament_python package neatgru_controller; all metadata is declared in setup.cfg."""

from setuptools import setup

setup()
