"""The control library imports and runs without rclpy."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import mwm_common
import mwm_hst_controller
import mwm_plant


def test_control_imports_without_rclpy() -> None:
    # the control library and the plain-Python packages it builds on (parameter schema, the
    # plant's machine facts); nothing of ROS
    roots = [
        Path(m.__file__).resolve().parents[1] for m in (mwm_hst_controller, mwm_common, mwm_plant)
    ]
    code = (
        "import sys\n"
        "import mwm_hst_controller.control as c\n"
        "import mwm_hst_controller.control.closed_loop\n"
        "out = c.HstController().update(0.0, c.OperatorCommand(), c.PlantFeedback(89.0, 0.0))\n"
        "assert out.pump_current_a == 0.0\n"
        "assert 'rclpy' not in sys.modules, 'rclpy imported'\n"
        "print('OK')\n"
    )
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(map(str, roots))
    r = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 0, r.stderr
    assert "OK" in r.stdout
