# Fault suite: EDC coil A short circuit.
# Coil A shorts from t = 5 s on: its maximum 920 mA, above the 820 mA end current, so full
# forward stroke whatever is commanded. Driving at full stroke (820 mA: ratio 1.0) the command
# and the stroke agree: nothing to detect until the operator's stop (from 5.5 s) takes the pump
# command back (inching, then the falling engine speed). The controller's stroke monitor trips
# when the stroke (1.0) has been more than stroke.band = 0.1 above its servo model for
# stroke.debounce_s = 0.2 s: the model leaves 1.0 at the servo's 2 strokes/s once the command
# falls, so the trip follows the command's fall below 0.9 by about 0.05 + 0.2 s. How fast the
# command falls is the operator model's (0.6 m/s^2 planned stop); measured: the trip at 6.48 s,
# within 2 s of the fault with 0.5 s to spare.
# The safe state (coils 0 mA, park brake, engine to idle) cannot centre the swashplate: coil A
# is shorted. The park brake (2 x 20 kN m, full after 0.5 s) blocks the wheels, so the pump's
# flow builds the loop pressure; the engine at idle gives at most 304 N m (full load at 850
# 1/min) and the pump (78 cm^3) takes 78e-6 * dp / (2 pi): 304 N m at dp = 245 bar, below the
# 420 bar relief. So the engine is lugged down and stalls (at 650 1/min) before the relief opens
# (measured: 280 bar at most, stall at 6.78 s, 0.3 s after the trip, the machine 0.14 m further
# at 0.2 m/s). Stalled, no charge pressure: the servo springs centre the swashplate and the park
# brake holds. The run ends at the stall (the operator's warning lamp): its status is
# "stalled". The machine is stopped by the stall, not by the controller (controller README,
# "Stroke monitor": the limitation).
name: coil_edc_a_short
extends: drive.yaml
title: "EDC coil A short circuit"
faults:
  - {name: the fault, fault: edc_a.short, from_s: 5}
expect:
  - name: full stroke while shorted
    signal: pump_displacement_ratio
    never_below: 0.98
    after: edc_a.short
  - {name: "stroke fault, safe state: coil A 0 mA", signal: cmd_pump_current_a, equals: 0, after: edc_a.short, within_s: 2}
  - {name: park brake applied, signal: cmd_park_brake_release, equals: false, after: edc_a.short, within_s: 2}
  - name: engine to idle
    signal: cmd_engine_speed_request
    within: {of: 89.01, tol: 0.5}
    after: edc_a.short
    within_s: 2
  # the trip (<= 2 s) + the park brake's 0.5 s to full torque: the stall comes by then
  - {name: the engine stalls, signal: engine_stalled, equals: true, after: edc_a.short, seen_within_s: 2.5}
  - {name: the run ends stalled, status: stalled}
  # The DTC (the CAN bridge's DTC table: SPN 520192 FMI 6, EDC coil A short; 0.2 s on debounce, a
  # DM1 at once on a change): active within 0.5 s and as long as the fault lasts (to the end).
  - {name: DM1 SPN 520192 FMI 6, dtc: {spn: 520192, fmi: 6}, after: edc_a.short, within_s: 0.5}
