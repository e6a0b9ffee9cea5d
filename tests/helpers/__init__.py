"""Shared helpers of the mwm-hil tests (importable as ``helpers`` from tests/)."""
