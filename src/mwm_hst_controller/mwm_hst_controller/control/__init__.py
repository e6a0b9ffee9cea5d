"""Plain-Python HST control law of mwm-hil (no ROS imports: usable and testable without rclpy).

Modules: :mod:`.params` (parameter set and YAML loader), :mod:`.law` (control law),
:mod:`.output_stage` (solenoid currents, PWM), :mod:`.controller` (``HstController``),
:mod:`.closed_loop` (controller + plant loop helper).
"""

from .controller import HstController, safe_output, validate_feedback, validate_operator
from .params import (
    RPM,
    ControllerParams,
    NodeParams,
    default_params_path,
    load_params_file,
    params_from_flat,
    params_to_flat,
)
from .signals import ControllerOutput, ControllerStatusData, OperatorCommand, PlantFeedback

__all__ = [
    "RPM",
    "ControllerOutput",
    "ControllerParams",
    "ControllerStatusData",
    "HstController",
    "NodeParams",
    "OperatorCommand",
    "PlantFeedback",
    "default_params_path",
    "load_params_file",
    "params_from_flat",
    "params_to_flat",
    "safe_output",
    "validate_feedback",
    "validate_operator",
]
