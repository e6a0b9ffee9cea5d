# Fault suite: engine speed sensor not available.
# The sensor reads 'not available': no valid value, so the safe state.
name: sensor_engine_speed_not_available
extends: drive.yaml
title: "engine speed sensor not available"
description: "engine_speed.not_available from t = 2 s while driving at 1.07 m/s."
faults:
  - {name: the fault, fault: engine_speed.not_available, from_s: 2}
expect:
  # The safe state (the built-in controller's reaction to a sensor without a valid value, the
  # issue's requirement: within 0.5 s of the fault): both EDC coils and the D8 coil at 0 mA,
  # the park brake applied, the engine to idle (850 1/min = 850 * 2 pi / 60 = 89.01 rad/s).
  - {name: EDC coil A 0 mA, signal: cmd_pump_current_a, equals: 0, after: engine_speed.not_available, within_s: 0.5}
  - {name: EDC coil B 0 mA, signal: cmd_pump_current_b, equals: 0, after: engine_speed.not_available, within_s: 0.5}
  - {name: D8 coil 0 mA, signal: cmd_motor_current, equals: 0, after: engine_speed.not_available, within_s: 0.5}
  - name: park brake applied
    signal: cmd_park_brake_release
    equals: false
    after: engine_speed.not_available
    within_s: 0.5
  - name: engine to idle
    signal: cmd_engine_speed_request
    within: {of: 89.01, tol: 0.5}
    after: engine_speed.not_available
    within_s: 0.5
  # The swashplate follows the 0 mA: 0.5 s to detect + 0.5 s for a full stroke at the servo's
  # rate limit (2 strokes/s) + 0.2 s for the tail of its 0.15 s lag (to 2 % of the stroke).
  - name: swashplate to neutral
    signal: pump_displacement_ratio
    within: {of: 0, tol: 0.02}
    after: engine_speed.not_available
    within_s: 1.2
  # At rest and held: 0.5 s to detect + 0.5 s for the park brake to engage + 1.07 m/s at
  # 2 m/s^2 or more (80 kN of park brake on 2 axles against 7000 kg could give 11 m/s^2; the
  # tyres and the hydrostatic braking decide) = 0.54 s: 1.54 s, so within 2 s, and it stays.
  - {name: at rest, at_rest: true, after: engine_speed.not_available, within_s: 2}
  # The DTC (the CAN bridge's DTC table: SPN 190 FMI 12, engine speed not available; 0.5 s on debounce, a DM1
  # at once on a change): active within 1 s, and it stays while the fault lasts.
  - {name: DM1 SPN 190 FMI 12, dtc: {spn: 190, fmi: 12}, after: engine_speed.not_available, within_s: 1}
