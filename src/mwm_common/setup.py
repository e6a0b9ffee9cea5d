"""setuptools build script of mwm_common: all of it is declared in setup.cfg."""

from setuptools import setup

setup()
