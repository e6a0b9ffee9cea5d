"""Fixtures of the bridge's unit tests."""

from __future__ import annotations

import pytest

from mwm_can_bridge.j1939 import find_default_dbc
from mwm_can_bridge.j1939.codec import J1939Codec


@pytest.fixture(scope="module")
def codec() -> J1939Codec:
    """The codec of the shipped DBC."""
    return J1939Codec(find_default_dbc())
