"""setuptools build script of mwm_desk: all of it is declared in setup.cfg."""

from setuptools import setup

setup()
