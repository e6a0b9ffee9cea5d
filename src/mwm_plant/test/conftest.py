"""Fixtures of the mwm_plant tests."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from mwm_plant.physics import Plant, load_params

# --import-mode=importlib keeps test folders off sys.path; the helpers module lives here
sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture(scope="session")
def params() -> dict[str, float]:
    return load_params()


@pytest.fixture()
def plant(params: dict[str, float]) -> Plant:
    return Plant(params)
