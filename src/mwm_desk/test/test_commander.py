"""The desk as a commander: saturation to the controller's and the plant's ranges, rejection of
non-numbers, and the held state when the page's heartbeat stops (no ROS)."""

from __future__ import annotations

import math

import pytest
from mwm_desk.commander import GEAR_PULSE_S, Commander, EnvironmentLimits

from mwm_hst_controller.control import validate_operator
from mwm_plant.physics.limits import check_environment


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture(scope="module")
def limits() -> EnvironmentLimits:
    return EnvironmentLimits()


def make(limits: EnvironmentLimits) -> tuple[Commander, Clock]:
    clock = Clock()
    return Commander(limits, timeout_s=1.0, now=clock), clock


def test_operator_inputs_saturate_and_non_numbers_are_rejected(limits: EnvironmentLimits) -> None:
    c, clock = make(limits)
    out = c.set_operator("accelerator_pedal", 1.7)
    assert out.accepted and out.applied == 1.0 and "saturated to 1" in out.note
    assert c.set_operator("joystick", -3).applied == -1.0
    assert c.set_operator("brake_pedal", -0.2).applied == 0.0
    assert c.set_operator("accelerator_pedal", 0.42).note == ""
    bad = c.set_operator("accelerator_pedal", float("nan"))
    assert not bad.accepted and "rejected" in bad.note
    assert not c.set_operator("direction", 2).accepted
    assert not c.set_operator("drive_mode", 5).accepted
    assert not c.set_operator("diff_lock", "yes").accepted
    assert not c.set_operator("no_such_field", 1).accepted
    assert c.set_operator("direction", -1).applied == -1
    assert (c.saturated, c.rejected) == (3, 5)
    op = c.operator
    assert (op.accelerator_pedal, op.joystick, op.brake_pedal, op.direction) == (
        0.42,
        -1.0,
        0.0,
        -1,
    )
    validate_operator(op)  # what goes out passes the controller's own check


def test_no_heartbeat_no_operator_input_and_the_controls_come_back_held(
    limits: EnvironmentLimits,
) -> None:
    c, clock = make(limits)
    c.set_operator("direction", 1)
    c.set_operator("accelerator_pedal", 0.9)
    c.set_operator("drive_mode", 1)
    assert c.operator_input(5) is None  # no page has beaten yet: nothing is published
    c.beat()
    clock.t += 0.5
    op = c.operator_input(7)
    assert op is not None and op.stamp_ns == 7 and op.direction == 1
    clock.t += 0.55  # 1.05 s after the last beat (timeout 1.0 s)
    assert c.operator_input(9) is None
    assert c.losses == 1
    held = c.operator
    # neutral, pedals and joystick released; the drive mode is kept
    assert (held.direction, held.accelerator_pedal, held.joystick, held.drive_mode) == (0, 0, 0, 1)
    c.beat()  # the page is back: it commands the held state, not the old pedal
    op = c.operator_input(11)
    assert op is not None and op.accelerator_pedal == 0.0 and op.direction == 0
    assert c.losses == 1


def test_a_gear_button_is_one_rising_edge(limits: EnvironmentLimits) -> None:
    c, clock = make(limits)
    c.beat()
    c.pulse("gear_up")
    clock.t += GEAR_PULSE_S - 0.05
    op = c.operator_input()
    assert op is not None and op.gear_up
    clock.t += 0.1
    c.beat()
    op = c.operator_input()
    assert op is not None and not op.gear_up


def test_environment_saturates_to_the_machines_envelope(limits: EnvironmentLimits) -> None:
    c, _ = make(limits)
    # the .msg file's limits: payload 0 .. body.max_payload_kg (2500), |slope| <= 0.4 rad
    out = c.set_environment("payload_mass", 99_999)
    assert out.applied == 2500.0 and "saturated" in out.note
    assert c.set_environment("payload_mass", 0.0).applied == 0.0
    out = c.set_environment("rolling_resistance", 0.9)
    assert out.applied == 0.6
    assert c.set_environment("loading_force", -5).applied == 0.0
    assert not c.set_environment("surface", "lava").accepted
    assert not c.set_environment("slope", "steep").accepted
    assert c.set_environment("surface", "ice").accepted
    out = c.set_environment("slope", 1.0)
    theta = c.environment_now.slope
    assert out.accepted and 0.0 < theta <= 0.4 and out.applied == theta
    # the steepest the machine stands on there: the plant accepts it, 0.01 rad more it refuses
    check_environment(theta, "ice", 0.0, limits.p)
    with pytest.raises(ValueError, match="cannot stand"):
        check_environment(theta + 0.01, "ice", 0.0, limits.p)
    # on dry asphalt it stands on 0.3 rad (mu about 1.2): the request is taken as it is
    c.set_environment("surface", "asphalt_dry")
    assert c.set_environment("slope", -0.3).applied == -0.3
    env = c.environment(3)
    assert env.stamp_ns == 3 and env.faults == "" and math.isclose(env.slope, -0.3)
