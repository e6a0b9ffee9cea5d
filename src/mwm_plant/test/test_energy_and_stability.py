"""Energy balance over a demanding run, and property-based stability of the kernel."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from plant_testlib import RPM

from mwm_plant.physics import TERRAINS, Plant, load_params, pack
from mwm_plant.physics import layout as L
from mwm_plant.physics.limits import clamp_command, max_standing_slope
from mwm_plant.physics.plant import LOSS_KEYS


def test_energy_balance_closes_within_half_percent() -> None:
    """Acceleration, shift, HST braking, service braking, slope, reversal, diff lock, payload."""
    pl = Plant(load_params())
    pl.set_environment(surface="field_path_dry")
    seq = [
        (dict(pump_current_a=0.82, engine_speed_request=2200 * RPM), {}, 8.0),
        (dict(motor_current=0.594), {}, 6.0),
        (dict(gear_request=2), {}, 6.0),
        (dict(pump_current_a=0.5, motor_current=0.0), {}, 4.0),  # HST braking
        (dict(pump_current_a=0.0, brake_torque_front=6000.0, brake_torque_rear=6000.0), {}, 6.0),
        (
            dict(brake_torque_front=0.0, brake_torque_rear=0.0, gear_request=1, diff_lock=True),
            dict(slope=math.atan(0.12), payload_mass=500.0),
            1.0,
        ),
        (dict(pump_current_a=0.75, engine_speed_request=2000 * RPM), {}, 10.0),
        (
            dict(pump_current_a=0.0, pump_current_b=0.75, diff_lock=False),
            dict(slope=-math.atan(0.08), loading_force=2000.0),
            12.0,
        ),
        (dict(pump_current_b=0.0, brake_torque_front=3000.0, brake_torque_rear=3000.0), {}, 6.0),
    ]
    for cmd, env, dur in seq:
        pl.set_command(**cmd)
        if env:
            pl.set_environment(**env)
        pl.advance(dur)
    e = pl.state()["energy"]
    losses = sum(e[k] for k in LOSS_KEYS)
    assert e["brake_loss"] > 1e3 and e["loading_work"] > 1e3 and e["line_loss"] > 1e3
    assert e["potential_energy"] != 0.0 and e["tyre_slip_loss"] > 0.0
    assert abs(e["balance_error"]) < 0.005 * losses, e
    # the engine side: fuel energy covers combustion; friction is inside it
    assert e["fuel_energy"] > e["engine_work"] + e["engine_friction_loss"]
    for k in LOSS_KEYS:
        assert e[k] >= -1e-6 * losses, k


PARAMS = load_params()
P = pack(PARAMS)


@st.composite
def segments(draw: st.DrawFn) -> list[tuple[dict, dict, float]]:
    """Random commands (some out of range: they are saturated as plant_node does) over random
    ACCEPTED environments: every terrain, payload up to the maximum, slopes up to the steepest
    the machine can stand on there (limits.max_standing_slope)."""
    n = draw(st.integers(1, 6))
    out = []
    for _ in range(n):
        side = draw(st.sampled_from(["a", "b"]))
        cur = draw(st.floats(0.0, 1.2))
        cmd = dict(
            pump_current_a=cur if side == "a" else 0.0,
            pump_current_b=cur if side == "b" else 0.0,
            motor_current=draw(st.floats(0.0, 1.0)),
            engine_speed_request=draw(st.floats(0.0, 400.0)),
            gear_request=draw(st.sampled_from([0, 1, 2, 3])),
            brake_torque_front=draw(st.floats(0.0, 30000.0)),
            brake_torque_rear=draw(st.floats(0.0, 30000.0)),
            diff_lock=draw(st.booleans()),
            park_brake_release=draw(st.booleans()),
        )
        surface = draw(st.sampled_from(sorted(TERRAINS)))
        payload = draw(st.floats(0.0, PARAMS["body.max_payload_kg"]))
        frac = draw(st.floats(-1.0, 1.0))
        sign = 1.0 if frac >= 0.0 else -1.0
        slope = frac * max_standing_slope(surface, payload, P, sign)
        env = dict(
            slope=slope,
            surface=surface,
            loading_force=draw(st.floats(0.0, 30000.0)),
            payload_mass=payload,
        )
        out.append((cmd, env, draw(st.floats(0.05, 3.0))))
    return out


def machine_speed_limit(params: dict) -> float:
    """Fastest the drive can carry the machine [m/s]: the engine at its overspeed limit, pump
    full, motor at its minimum displacement, second gear, no leakage: 293.2 rad/s * 78 / (0.4 * 110)
    / (1 * 20) * 0.5 m = 13.0 m/s (46.8 km/h)."""
    we = params["engine.overspeed_rpm"] * RPM
    q = params["hst.pump_displacement_cc"] / (
        params["hst.motor_displacement_cc"] * params["hst.motor_min_ratio"]
    )
    i = (
        min(params["gearbox.ratio_1"], params["gearbox.ratio_2"])
        * params["differential.final_ratio"]
    )
    return we * q / i * params["wheels.radius_m"]


def test_machine_speed_limit_by_hand() -> None:
    assert machine_speed_limit(PARAMS) == pytest.approx(12.99, abs=0.01)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(segments())
def test_random_accepted_environments_and_commands_stay_physical(seq: list) -> None:
    """Speeds, shaft speeds and pressures within the machine's physical limits, the energy
    balance closed, nothing non-finite."""
    pl = Plant(PARAMS)
    p = pl.p
    v_max = machine_speed_limit(PARAMS)
    w_motor_max = PARAMS["hst.motor_max_speed_rpm"] * RPM
    w_engine_max = PARAMS["engine.overspeed_rpm"] * RPM
    for cmd, env, dur in seq:
        applied, _ = clamp_command(cmd, p)
        pl.set_command(**applied)
        pl.set_environment(**env)
        for _ in range(int(dur / 0.05)):
            pl.advance(0.05)
            x = pl.x
            assert np.all(np.isfinite(x)) and np.all(np.isfinite(pl.y))
            dp = abs(x[L.X_PA] - x[L.X_PB])
            # the relief setting plus the overshoot its conductance allows at full flow
            assert dp < p[L.P_H_PREL] + 25e5
            assert x[L.X_PA] >= 0.0 and x[L.X_PB] >= 0.0
            assert p[L.P_H_ZMMIN] - 1e-9 <= x[L.X_ZM] <= 1.0 + 1e-9
            assert -1.0 - 1e-9 <= x[L.X_ZP] <= 1.0 + 1e-9
            assert 0.0 <= x[L.X_WE] < w_engine_max
            assert abs(x[L.X_WM]) < w_motor_max
            assert abs(x[L.X_V]) < v_max
            for w in (x[L.X_WF], x[L.X_WR]):  # no wheel spins beyond the machine's speed
                assert abs(w) * p[L.P_W_R] < v_max
            assert 0.0 <= x[L.X_PARK_T] <= p[L.P_PB_TMAX]
    st_ = pl.state()
    assert all(math.isfinite(v) for v in st_.values() if isinstance(v, float))
    e = st_["energy"]
    assert all(math.isfinite(v) for v in e.values())
    losses = sum(e[k] for k in LOSS_KEYS)
    # A shift whose synchroniser works against braked axles leaves up to about 3 % (known,
    # README "Numerics"); everything else closes within 0.1 %.
    assert abs(e["balance_error"]) < 0.04 * losses + 100.0, e


def test_physics_has_no_ros_import() -> None:
    code = (
        "import sys; import mwm_plant.physics as m; m.Plant().advance(0.1); "
        "assert not [k for k in sys.modules if k.startswith(('rclpy', 'rosidl'))]"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
