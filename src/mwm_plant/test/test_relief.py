"""The high-pressure relief's pressure-flow characteristic (README "Relief valves and the
pressure peaks"): cross-port and differential, cracking at hst.relief_pressure_bar (420 bar)
above the low line, passing hst.relief_conductance_lpm_bar (30 l/min) per bar above it; the low
line stays at the charge pressure (25 bar, less the check valves' drop), so the high line reads
445 bar and more while it is open. Hand-computed from the packaged parameters."""

from __future__ import annotations

import math

import pytest

from mwm_plant.physics import Plant, load_params

RPM = 2 * math.pi / 60
LPM = 1e-3 / 60  # m^3/s per l/min
BAR = 1e5
D_P = 78e-6 / (2 * math.pi)  # pump [m^3/rad]
D_M = 110e-6 / (2 * math.pi)  # motor
W_R, P_R = 2000 * RPM, 300 * BAR  # rating point of the efficiencies
ETA_V = 0.97  # volumetric efficiency of both units
INT_SHARE = 0.7  # cross-port share of the volumetric loss; the rest to the case
P_RELIEF, K_RELIEF = 420 * BAR, 30 * LPM / BAR
P_CHARGE, K_CHECK = 25 * BAR, 50 * LPM / BAR


def leak(d: float, share: float) -> float:
    """Laminar leakage coefficient [m^3/(s Pa)]: the rated loss (1 - eta_v) D w_r at p_r."""
    return share * (1 - ETA_V) * d * W_R / P_R


K_INT = leak(D_P, INT_SHARE) + leak(D_M, INT_SHARE)
K_EXT = leak(D_P, 1 - INT_SHARE) + leak(D_M, 1 - INT_SHARE)


@pytest.mark.parametrize("zp", [0.3, 0.5])
def test_a_stalled_motor_sends_the_pump_flow_over_the_relief(zp: float) -> None:
    """Machine held by its brakes, pump stroked to ``zp``: the motor cannot turn, so the pump
    flow less the leakage goes over the relief valve from A to B."""
    pl = Plant(load_params())
    pl.set_command(
        pump_current_a=0.350 + zp * (0.820 - 0.350),  # EDC: 350 mA = 0, 820 mA = full
        engine_speed_request=2000 * RPM,
        brake_torque_front=20000.0,
        brake_torque_rear=20000.0,
        park_brake_release=False,
    )
    pl.advance(3.0)
    st = pl.state()
    assert abs(st["motor_speed"]) < 0.05 and st["relief_valve_open"]
    w = st["engine_speed"]  # the governor's speed under this load (an input of the hand value)
    pa, pb = st["pressure_a"], st["pressure_b"]
    # line B: the check valve makes up the case leakage of both lines
    pb_hand = P_CHARGE - K_EXT * (pa + pb) / K_CHECK
    assert pb == pytest.approx(pb_hand, abs=0.01 * BAR)
    # line A: pump flow = relief + cross-port leakage + case leakage
    dp = pa - pb
    q_relief = D_P * zp * w - K_INT * dp - K_EXT * pa
    assert dp == pytest.approx(P_RELIEF + q_relief / K_RELIEF, abs=0.01 * BAR)
    # 78 cm^3 x 2000 rpm = 156 l/min at full stroke, less 16.1 l/min leakage at 420-445 bar
    assert q_relief / LPM == pytest.approx(zp * 156 * w / (2000 * RPM) - 16.1, abs=0.5)
    assert 445 * BAR < pa < (445 + zp * 156 / 30) * BAR
