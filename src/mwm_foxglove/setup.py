"""setuptools build script of mwm_foxglove: all of it is declared in setup.cfg."""

from setuptools import setup

setup()
