"""rosbag2 (MCAP) writing and reading with the pure-Python `rosbags` library; no ROS import.

The project's message types are registered from the installed ``.msg`` files of
mwm_interfaces, so the bag carries their full definitions and ``ros2 bag info/play`` and any
MCAP reader can decode it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from mwm_common.messages import INTERFACES, MESSAGES

MSG_NAMES = tuple(c.__name__ for c in MESSAGES)


def _msg_dir() -> Path:
    env = os.environ.get("MWM_INTERFACES_MSG_DIR")
    if env:
        return Path(env)
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory(INTERFACES)) / "msg"
    except Exception:  # noqa: BLE001 - fall back to the source tree
        return Path(__file__).resolve().parents[2] / INTERFACES / "msg"


def typestore() -> Any:
    """Jazzy's standard types plus the mwm_interfaces messages."""
    ts = get_typestore(Stores.ROS2_JAZZY)
    types: dict[str, Any] = {}
    d = _msg_dir()
    for name in MSG_NAMES:
        text = (d / f"{name}.msg").read_text()
        types.update(get_types_from_msg(text, f"{INTERFACES}/msg/{name}"))
    ts.register(types)
    return ts
