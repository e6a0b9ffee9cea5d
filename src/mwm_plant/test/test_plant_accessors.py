"""Plant accessors used by plant_node (instead of reaching into the kernel vectors)."""

from __future__ import annotations

import math

import pytest

from mwm_plant.physics import Plant, load_params


def test_idle_speed_and_step() -> None:
    pl = Plant()
    assert pl.idle_speed == pytest.approx(850.0 * math.pi / 30, rel=1e-12)  # plant.yaml
    assert pl.step_s == 0.001
    slow = Plant({**load_params(), "engine.idle_speed_rpm": 900.0, "sim.step_s": 0.002})
    assert slow.idle_speed == pytest.approx(900.0 * math.pi / 30, rel=1e-12)
    assert slow.step_s == 0.002
    slow.set_command(engine_speed_request=slow.idle_speed)
    slow.advance(2.0)
    assert slow.state()["engine_speed"] == pytest.approx(900.0 * math.pi / 30, rel=0.02)


def test_set_params_keeps_the_step() -> None:
    pl = Plant()
    values = {**load_params(), "body.mass_kg": 8000.0}
    pl.set_params(values)
    assert pl.params["body.mass_kg"] == 8000.0
    assert pl.state()["total_mass"] == 8000.0
    with pytest.raises(ValueError, match="sim.step_s"):
        pl.set_params({**values, "sim.step_s": 0.002, "body.mass_kg": 9000.0})
    assert pl.params["body.mass_kg"] == 8000.0 and pl.step_s == 0.001  # untouched


def test_environment_snapshot_and_restore_leave_the_commands() -> None:
    pl = Plant()
    pl.set_environment(slope=0.1, surface="asphalt_dry", payload_mass=500.0, loading_force=1e4)
    snap = pl.environment_snapshot()
    pl.set_environment(slope=-0.1, surface="snow", payload_mass=0.0, loading_force=0.0)
    pl.set_command(pump_current_a=0.5)
    pl.restore_environment(snap)
    assert pl.surface == "asphalt_dry"
    st = pl.state()
    assert (st["slope"], st["loading_force"]) == (0.1, 1e4)
    pl.set_environment()  # applied payload: checked again, unchanged
    pl.advance(0.01)
    assert pl.state()["payload_mass"] == 500.0
    assert float(pl.u[0]) == 0.5  # the command set after the snapshot stays
