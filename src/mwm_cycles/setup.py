"""setuptools build script of mwm_cycles: all of it is declared in setup.cfg."""

from setuptools import setup

setup()
