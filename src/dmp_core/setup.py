"""Build script of the dmp_core ROS package: the metadata is declared in setup.cfg.

colcon reads setup.cfg alone when this file calls a bare ``setup()``.
"""

from setuptools import setup

setup()
