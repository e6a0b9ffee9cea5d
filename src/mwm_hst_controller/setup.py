"""setuptools build script of mwm_hst_controller: all of it is declared in setup.cfg."""

from setuptools import setup

setup()
