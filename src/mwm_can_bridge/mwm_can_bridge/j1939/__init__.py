"""Plain-Python SAE J1939 layer of mwm_can_bridge (no ROS imports).

Modules: :mod:`.ids` (29-bit identifiers), :mod:`.codec` (DBC codec with J1939 ranges),
:mod:`.mapping` (SI <-> J1939 units), :mod:`.address_claim` (J1939-81),
:mod:`.scheduler`, :mod:`.dispatcher`, :mod:`.bus` (resilient python-can bus),
:mod:`.busload`, :mod:`.bridge` (the core), :mod:`.runner` (threads).
"""

from __future__ import annotations

import os
from pathlib import Path

DBC_NAME = "mwm_j1939.dbc"


def find_default_dbc() -> str:
    """Path of the package's DBC: $MWM_J1939_DBC, else the source tree's ``dbc/`` or the
    installed ``share/mwm_can_bridge/dbc/`` found above this module."""
    env = os.environ.get("MWM_J1939_DBC", "")
    if env:
        return env
    here = Path(__file__).resolve().parent
    for parent in here.parents:
        for cand in (
            parent / "dbc" / DBC_NAME,
            parent / "share" / "mwm_can_bridge" / "dbc" / DBC_NAME,
        ):
            if cand.is_file():
                return str(cand)
    raise FileNotFoundError(f"{DBC_NAME} not found above {here}; set MWM_J1939_DBC")
