"""Plain-Python (numba-compiled) physics of the 4WD hydrostatic telehandler; no ROS import.

Public API: :class:`Plant`, :func:`load_params`, :class:`ParameterError`, the terrain table
and the HST design calculator (:mod:`mwm_plant.physics.design`).

The names are loaded on first use (PEP 562): ``from mwm_plant.physics.params import ...``
(the machine facts the controller, the driver and the CAN bridge read) must not pay for
numba, which the integrator needs and they do not: about 1.2 s of CPU at each node start.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .packing import pack
    from .params import ParameterError, default_params_path, defaults, load_params
    from .plant import Plant
    from .surfaces import BURCKHARDT, TERRAINS, terrain

_WHERE = {
    "pack": "packing",
    "ParameterError": "params",
    "default_params_path": "params",
    "defaults": "params",
    "load_params": "params",
    "Plant": "plant",
    "BURCKHARDT": "surfaces",
    "TERRAINS": "surfaces",
    "terrain": "surfaces",
}

__all__ = [
    "BURCKHARDT",
    "ParameterError",
    "Plant",
    "TERRAINS",
    "default_params_path",
    "defaults",
    "load_params",
    "pack",
    "terrain",
]


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
