"""The one place where SI values of the ROS messages become J1939 signal values and back.

ROS side (REP 103, SI): rad/s, Pa, m/s, m^3/s, A, N m, ratios in [1].
J1939 side (DBC units): rpm, kPa, km/h, L/h, L/min, mA, N m, %.

==========================  =====================================  ===========================
J1939 signal (message)      from / to                              conversion
==========================  =====================================  ===========================
EngineSpeed (EEC1)          MachineState.engine_speed              rpm = rad/s * 60/(2 pi)
ActualEngPercentTorque      MachineState.engine_torque             % = 100 * T / T_ref
DriversDemandEngPct., EDPT  MachineState.fuel_rack                 % = 100 * fuel_rack
AccelPedalPos1 (EEC2)       OperatorInput.accelerator_pedal        % = 100 * pedal
EngPercentLoadAtCurSpeed    MachineState.fuel_rack                 % = 100 * fuel_rack
EngFuelRate (LFE1)          MachineState.fuel_rate                 L/h = m^3/s * 3.6e6
EngInstantaneousFuelEcon.   velocity, fuel_rate                    km/L = km/h / (L/h)
WheelBasedVehicleSpeed      MachineState.velocity                  km/h = |m/s| * 3.6
BrakeSwitch (CCVS1)         front/rear_brake_torque                on if sum > 1 N m
ParkingBrakeSwitch (CCVS1)  MachineState.park_brake_applied        00 off, 01 on (SPN 70)
TransOutputShaftSpeed       gearbox_output_speed                   rpm = |rad/s| * 60/(2 pi)
TransInputShaftSpeed        motor_speed                            rpm = |rad/s| * 60/(2 pi)
TransSelected/CurrentGear   gear_target / gear                     gear number (0 = neutral)
TransActualGearRatio        motor_speed / gearbox_output_speed     ratio (NA below 1 rad/s)
LoopPressureA/B (HSTS1)     pressure_a / pressure_b                kPa = Pa / 1000
Pump/MotorDisplacementRatio pump/motor_displacement_ratio          % = 100 * ratio
MotorSpeed (HSTS2)          motor_speed                            rpm = rad/s * 60/(2 pi)
DirectionalVehicleSpeed     velocity                               km/h = m/s * 3.6 (signed)
PumpFlow (HSTS2)            pump_flow                              L/min = m^3/s * 60000
EngRqedSpeed (TSC1)         ActuatorCommand.engine_speed_request   rad/s = rpm * 2 pi/60
EdcCurrentA/B, D8 (HCMD1)   pump_current_a/b, motor_current        A = mA / 1000
BrakeTorqueFront/RearRq     brake_torque_front/rear                N m (no conversion)
TransRqedGear (TC1)         gear_request                           1, 2; 0 = keep
DiffLockRq (HCMD2)          diff_lock                              00 off, 01 on
ParkBrakeReleaseRq (HCMD2)  park_brake_release                     00 apply, 01 release
==========================  =====================================  ===========================
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from mwm_common.faults import NOT_AVAILABLE
from mwm_common.messages import ActuatorCommand, MachineState, OperatorInput

from .codec import ERROR, NA, DecodedMessage, Status, Value

RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)
RPM_TO_RAD_S = 2.0 * math.pi / 60.0
M3S_TO_L_H = 3.6e6
M3S_TO_L_MIN = 6.0e4
MS_TO_KMH = 3.6
PA_TO_KPA = 1.0e-3
A_TO_MA = 1.0e3
MA_TO_A = 1.0e-3
RATIO_TO_PCT = 100.0

BRAKE_SWITCH_THRESHOLD_NM = 1.0
LOW_IDLE_PEDAL = 0.02
MIN_FUEL_RATE_FOR_ECONOMY_L_H = 0.05
MIN_OUTPUT_SPEED_FOR_RATIO = 1.0  # rad/s


# The bridge's view of the ROS side is the messages themselves (the dataclasses of
# mwm_common.messages; the node converts with mwm_common.ros_messages).
PlantState = MachineState
OperatorState = OperatorInput
Command = ActuatorCommand


def state2(flag: bool | None) -> Value:
    """J1939 2-bit state: 00 off, 01 on, 11 not available."""
    if flag is None:
        return NA
    return 1 if flag else 0


def rpm(rad_s: float) -> float:
    return rad_s * RAD_S_TO_RPM


@dataclass
class EngineContext:
    """Values the engine messages need besides the plant state."""

    reference_torque: float  # N m, SPN 544 (BridgeConfig.reference_torque: the plant's)
    engine_address: int = 0x00
    transmission_address: int = 0x03
    speed_controller: int | None = None  # SA of the TSC1 sender while overriding
    gear_controller: int | None = None  # SA of the TC1 sender while its request is current


# Sensor faults as the ECU sees them: the signals each faulty sensor (MachineState field of
# mwm_common.faults.SENSOR_FIELDS) feeds. A reading without a valid value puts the J1939 error
# indicator (dropout: 0xFE.. / 10) or "not available" (0xFF.. / 11) on each of them.
SENSOR_SIGNALS: dict[str, tuple[tuple[str, str], ...]] = {
    "engine_speed": (("EEC1", "EngineSpeed"),),
    "velocity": (
        ("CCVS1", "WheelBasedVehicleSpeed"),
        ("HSTS2", "DirectionalVehicleSpeed"),
        ("LFE1", "EngInstantaneousFuelEconomy"),
    ),
    "pressure_a": (("HSTS1", "LoopPressureA"),),
    "pressure_b": (("HSTS1", "LoopPressureB"),),
    "pump_displacement_ratio": (("HSTS1", "PumpDisplacementRatio"),),
    "motor_displacement_ratio": (("HSTS1", "MotorDisplacementRatio"),),
}
# (readings, status) of mwm_common.faults.SensorFaults.apply
SensorReadings = tuple[dict[str, float], dict[str, str]]


def plant_signals(
    p: PlantState | None,
    op: OperatorState | None,
    ctx: EngineContext,
    sensors: SensorReadings | None = None,
) -> dict[str, dict[str, Value]]:
    """Signal values of every periodic message built from the plant (and operator) state.

    ``p`` None (no MachineState yet or stale) gives all-not-available messages, so the ECU
    still sees the emulated ECUs alive but no data. ``sensors``: what the sensors read under
    sensor faults (:data:`SENSOR_SIGNALS`); None = the true values.
    """
    if p is not None and sensors is not None:
        read: dict[str, Any] = dict(sensors[0])
        faulty = plant_signals(dataclasses.replace(p, **read), op, ctx)
        for fld, status in sensors[1].items():
            for msg, sig in SENSOR_SIGNALS.get(fld, ()):
                faulty[msg][sig] = NA if status == NOT_AVAILABLE else ERROR
        return faulty
    out: dict[str, dict[str, Value]] = {}
    pedal: Value = NA if op is None else RATIO_TO_PCT * op.accelerator_pedal
    if p is None:
        for name in ("EEC1", "EEC2", "LFE1", "CCVS1", "ETC1", "ETC2", "HSTS1", "HSTS2"):
            out[name] = {}
        out["EEC2"] = {"AccelPedalPos1": pedal}
        return out
    fuel_pct = RATIO_TO_PCT * p.fuel_rack
    out["EEC1"] = {
        "EngineSpeed": rpm(p.engine_speed),
        "ActualEngPercentTorque": RATIO_TO_PCT * p.engine_torque / ctx.reference_torque,
        "DriversDemandEngPercentTorque": fuel_pct,
        "EngineDemandPercentTorque": fuel_pct,
        "SrcAddrOfControllingDevForEngCtrl": (
            ctx.engine_address if ctx.speed_controller is None else ctx.speed_controller
        ),
    }
    out["EEC2"] = {
        "AccelPedalPos1": pedal,
        "AccelPedal1LowIdleSwitch": (
            NA if op is None else state2(op.accelerator_pedal <= LOW_IDLE_PEDAL)
        ),
        "EngPercentLoadAtCurrentSpeed": fuel_pct,
    }
    fuel_l_h = p.fuel_rate * M3S_TO_L_H
    speed_kmh = abs(p.velocity) * MS_TO_KMH
    out["LFE1"] = {
        "EngFuelRate": fuel_l_h,
        "EngInstantaneousFuelEconomy": (
            speed_kmh / fuel_l_h if fuel_l_h >= MIN_FUEL_RATE_FOR_ECONOMY_L_H else NA
        ),
    }
    out["CCVS1"] = {
        "WheelBasedVehicleSpeed": speed_kmh,
        "BrakeSwitch": state2(
            p.front_brake_torque + p.rear_brake_torque > BRAKE_SWITCH_THRESHOLD_NM
        ),
        "ParkingBrakeSwitch": state2(p.park_brake_applied),
    }
    shifting = p.gear == 0 or p.gear != p.gear_target
    out["ETC1"] = {
        "TransDrivelineEngaged": state2(p.gear != 0),
        "TransShiftInProcess": state2(shifting),
        "TransOutputShaftSpeed": rpm(abs(p.gearbox_output_speed)),
        "TransInputShaftSpeed": rpm(abs(p.motor_speed)),
        "SrcAddrOfControllingDevForTransCtrl": (
            ctx.transmission_address if ctx.gear_controller is None else ctx.gear_controller
        ),
    }
    ratio: Value = NA
    if abs(p.gearbox_output_speed) >= MIN_OUTPUT_SPEED_FOR_RATIO:
        ratio = abs(p.motor_speed / p.gearbox_output_speed)
    out["ETC2"] = {
        "TransSelectedGear": float(p.gear_target),
        "TransCurrentGear": float(p.gear),
        "TransActualGearRatio": ratio,
    }
    out["HSTS1"] = {
        "LoopPressureA": p.pressure_a * PA_TO_KPA,
        "LoopPressureB": p.pressure_b * PA_TO_KPA,
        "PumpDisplacementRatio": RATIO_TO_PCT * p.pump_displacement_ratio,
        "MotorDisplacementRatio": RATIO_TO_PCT * p.motor_displacement_ratio,
    }
    out["HSTS2"] = {
        "MotorSpeed": rpm(p.motor_speed),
        "DirectionalVehicleSpeed": p.velocity * MS_TO_KMH,
        "PumpFlow": p.pump_flow * M3S_TO_L_MIN,
        "ReliefValveOpen": state2(p.relief_valve_open),
        "PressureOverrideActive": state2(p.pressure_override_active),
        "DiffLocked": state2(p.diff_locked),
        "EngineStalled": state2(p.engine_stalled),
    }
    return out


def operator_signals(op: OperatorState) -> dict[str, Value]:
    """OPI1 signal values."""
    direction: Value = {-1: 2, 0: 0, 1: 1}.get(int(op.direction), NA)
    return {
        "AcceleratorPedalPos": RATIO_TO_PCT * op.accelerator_pedal,
        "BrakePedalPos": RATIO_TO_PCT * op.brake_pedal,
        "JoystickPos": RATIO_TO_PCT * op.joystick,
        "DriveMode": int(op.drive_mode) if op.drive_mode in (0, 1) else NA,
        "WorkMode": state2(op.work_mode),
        "GearUpSwitch": state2(op.gear_up),
        "GearDownSwitch": state2(op.gear_down),
        "DiffLockSwitch": state2(op.diff_lock),
        "TravelDirection": direction,
    }


def operator_from_signals(d: DecodedMessage) -> OperatorState:
    """OPI1 back to an OperatorState (not-available fields become the defaults)."""

    def pct(sig: str) -> float:
        v = d.value(sig)
        return 0.0 if v is None else v / RATIO_TO_PCT

    def flag(sig: str) -> bool:
        return d.value(sig) == 1

    direction = {0: 0, 1: 1, 2: -1}.get(int(d.value("TravelDirection") or 0), 0)
    return OperatorState(
        drive_mode=int(d.value("DriveMode") or 0),
        work_mode=flag("WorkMode"),
        direction=direction,
        accelerator_pedal=pct("AcceleratorPedalPos"),
        joystick=pct("JoystickPos"),
        brake_pedal=pct("BrakePedalPos"),
        gear_up=flag("GearUpSwitch"),
        gear_down=flag("GearDownSwitch"),
        diff_lock=flag("DiffLockSwitch"),
    )


# --- commands (ECU -> bridge, and bridge -> bus in mirror mode) -------------------------

TSC1_NO_OVERRIDE = 0
TSC1_SPEED_CONTROL = 1
PARK_BRAKE_APPLY = 0
PARK_BRAKE_RELEASE = 1


def command_signals(cmd: Command) -> dict[str, dict[str, Value]]:
    """Signal values of TSC1, HCMD1, TC1 and HCMD2 for a command (mirror mode)."""
    return {
        "TSC1": {
            "EngOverrideCtrlMode": TSC1_SPEED_CONTROL,
            "EngRqedSpeed_SpeedLimit": rpm(cmd.engine_speed_request),
        },
        "HCMD1": {
            "EdcCurrentA": cmd.pump_current_a * A_TO_MA,
            "EdcCurrentB": cmd.pump_current_b * A_TO_MA,
            "D8Current": cmd.motor_current * A_TO_MA,
        },
        "TC1": {"TransRqedGear": float(cmd.gear_request) if cmd.gear_request in (1, 2) else NA},
        "HCMD2": {
            "BrakeTorqueFrontRq": cmd.brake_torque_front,
            "BrakeTorqueRearRq": cmd.brake_torque_rear,
            "DiffLockRq": state2(cmd.diff_lock),
            "ParkBrakeReleaseRq": PARK_BRAKE_RELEASE
            if cmd.park_brake_release
            else PARK_BRAKE_APPLY,
        },
    }


@dataclass(frozen=True)
class CurrentsResult:
    """Decoded HCMD1: currents in A; ``clamped``: signals saturated to their DBC maximum;
    or ``reject`` reason (frame ignored: the previous command holds until the timeout)."""

    pump_current_a: float = 0.0
    pump_current_b: float = 0.0
    motor_current: float = 0.0
    clamped: tuple[str, ...] = ()
    substituted: int = 0  # channels that were not available and set to 0 A
    reject: str | None = None


def currents_from_signals(d: DecodedMessage) -> CurrentsResult:
    """HCMD1 -> currents. A current above its DBC maximum (EDC 920 mA, D8 750 mA) saturates
    to that maximum, as the solenoid driver would (the channel is named in ``clamped``);
    a channel *not available* commands 0 A on it (an ECU that does not drive that solenoid:
    de-energised, pump stroke 0 on that side, maximum motor displacement); a channel *error*
    or indicator (the ECU reports its own value as wrong, J1939's "not a number") rejects the
    frame."""
    out: list[float] = []
    clamped: list[str] = []
    subst = 0
    for sig in ("EdcCurrentA", "EdcCurrentB", "D8Current"):
        v: float | None
        if d.status[sig] in (Status.ERROR, Status.INDICATOR):
            return CurrentsResult(reject="error")
        if d.status[sig] is Status.OUT_OF_RANGE:
            v = d.maximum(sig)
            clamped.append(sig)
        else:
            v = d.value(sig)
        if v is None:
            subst += 1
            v = 0.0
        out.append(v * MA_TO_A)
    return CurrentsResult(out[0], out[1], out[2], tuple(clamped), subst)


def speed_request_from_tsc1(
    d: DecodedMessage, lo: float, hi: float
) -> tuple[float | None, str | None, bool]:
    """TSC1 -> (engine speed request in rad/s or None for "no override", problem or None,
    clamped). A speed request outside the governor range [lo, hi] rad/s saturates to it."""
    mode = d.value("EngOverrideCtrlMode")
    if mode == TSC1_NO_OVERRIDE:
        return None, None, False
    if mode != TSC1_SPEED_CONTROL:
        return None, "unsupported_mode", False
    speed = d.value("EngRqedSpeed_SpeedLimit")
    if speed is None:
        return None, "speed_not_available", False
    w = speed * RPM_TO_RAD_S
    if w < lo or w > hi:
        return min(max(w, lo), hi), None, True
    return w, None, False


def gear_from_tc1(d: DecodedMessage) -> tuple[int, str | None]:
    """TC1 -> (gear_request 1/2 or 0 = keep, problem or None)."""
    st = d.status["TransRqedGear"]
    if st is Status.NOT_AVAILABLE:
        return 0, None
    v = d.value("TransRqedGear")
    if v in (1.0, 2.0):
        return int(v or 0), None
    return 0, "unsupported_gear"


@dataclass(frozen=True)
class BrakesResult:
    """Decoded HCMD2, or ``reject`` reason (frame ignored: the previous request holds)."""

    front: float = 0.0
    rear: float = 0.0
    diff_lock: bool = False
    park_brake_release: bool = False
    reject: str | None = None


def brakes_from_hcmd2(d: DecodedMessage, diff_lock_before: bool) -> BrakesResult:
    """HCMD2 -> brake torques (N m, passed through: the plant saturates them to the brake's
    maximum), diff lock and park brake release. A brake torque not available, error or
    indicator rejects the frame (a brake request that cannot be read must never become
    0 N m); diff lock 11 keeps the last request, 10 (error) disengages; park brake 01 and 11
    (not available: an ECU that does not know the signal) release it, 00 and 10 apply it."""
    front = d.value("BrakeTorqueFrontRq")
    rear = d.value("BrakeTorqueRearRq")
    if front is None or rear is None:
        return BrakesResult(reject="brake_na_or_error")
    st = d.status["DiffLockRq"]
    if st is Status.NOT_AVAILABLE:
        lock = diff_lock_before
    else:
        lock = d.value("DiffLockRq") == 1
    pb = d.status["ParkBrakeReleaseRq"]
    release = pb is Status.NOT_AVAILABLE or d.value("ParkBrakeReleaseRq") == PARK_BRAKE_RELEASE
    return BrakesResult(front, rear, lock, release)
