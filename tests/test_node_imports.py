"""The nodes that do not integrate the physics do not import numba: importing it costs about
1.2 s of CPU (1.4 of the 1.7 s a controller node took to refuse a bad parameter), paid at every
start of the controller, the driver and the CAN bridge, under launch, in every test. They read
the machine's facts from ``mwm_plant.physics.params``, which needs only the parameter schema."""

from __future__ import annotations

import subprocess
import sys

import pytest

pytestmark = pytest.mark.ros_graph  # the node modules import rclpy


@pytest.mark.parametrize(
    "module",
    [
        "mwm_hst_controller.controller_node",
        "mwm_cycles.driver_node",
        "mwm_can_bridge.can_bridge_node",
        "mwm_bringup.recorder_node",
        "mwm_foxglove.foxglove_node",
    ],
)
def test_node_module_imports_without_numba(module: str) -> None:
    code = (
        "import sys\n"
        f"import {module}\n"
        "assert 'rclpy' in sys.modules\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] == 'numba')[:3])\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]", f"{module} imports numba: {r.stdout.strip()}"


def test_the_plant_still_gets_its_integrator() -> None:
    """The lazy names of ``mwm_plant.physics`` resolve to the numba-compiled plant."""
    code = (
        "import sys\n"
        "import mwm_plant.physics as p\n"
        "assert 'numba' not in sys.modules\n"
        "plant = p.Plant(p.load_params())\n"
        "assert 'numba' in sys.modules\n"
        "print(type(plant).__module__, p.terrain('asphalt_dry').name)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["mwm_plant.physics.plant", "asphalt_dry"]
