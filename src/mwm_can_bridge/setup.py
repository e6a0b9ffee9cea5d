"""setuptools build script of mwm_can_bridge: all of it is declared in setup.cfg."""

from setuptools import setup

setup()
