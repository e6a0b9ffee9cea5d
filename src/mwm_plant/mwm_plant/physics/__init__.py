"""Plain-Python (numba-compiled) physics of the 4WD hydrostatic telehandler; no ROS import.

Public API: :class:`Plant`, :func:`load_params`, :class:`ParameterError`, the terrain table
and the HST design calculator (:mod:`mwm_plant.physics.design`).
"""

from .packing import pack
from .params import ParameterError, default_params_path, defaults, load_params
from .plant import Plant
from .surfaces import BURCKHARDT, TERRAINS, terrain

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
