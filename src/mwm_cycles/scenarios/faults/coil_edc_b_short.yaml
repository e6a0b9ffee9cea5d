# Fault suite: EDC coil B short circuit.
# Driving forward (coil A: 820 mA, the end current) coil B shorts to its maximum 920 mA at
# t = 2 s: the servo sees both coils at or beyond the end current, net 0: the swashplate goes
# to neutral at 2 strokes/s (the command stays 1.0). The stroke monitor trips when the stroke
# has been more than 0.1 below its servo model (which stays at 1.0) for 0.2 s: 0.1 of stroke at
# 2 strokes/s is 0.05 s, + 0.2 s: about 0.25 s (measured 2.25 s), so within 0.5 s.
# The safe state takes coil A to 0 mA: coil B's 920 mA alone now commands full REVERSE stroke,
# and the swashplate goes on through neutral into reverse (measured -0.62 at most) while the
# park brake engages (0.5 s): the blocked loop reaches the 420 bar relief and the pump takes
# 78e-6 * 420e5 / (2 pi) = 521 N m from an engine that gives 304 N m at idle: the engine
# stalls (measured at 2.82 s), the charge pressure goes, the servo springs centre the
# swashplate. The machine, braked by the loop and the park brake from 0.59 m/s at the trip,
# is at rest by about 2.5 s and barely moves backwards (the park brake, 40 kN m, and the hold
# brake, 6 kN m, against at most 39.6 kN m at the wheels from 420 bar on the 110 cm^3 motor in
# first gear: held). The run ends at the stall, "stalled". (The safe state makes the shorted coil
# B win: controller README, "Stroke monitor", the limitation.)
name: coil_edc_b_short
extends: drive.yaml
title: "EDC coil B short circuit"
faults:
  - {name: the fault, fault: edc_b.short, from_s: 2}
expect:
  - {name: "stroke fault, safe state: coil A 0 mA", signal: cmd_pump_current_a, equals: 0, after: edc_b.short, within_s: 0.5}
  - {name: park brake applied, signal: cmd_park_brake_release, equals: false, after: edc_b.short, within_s: 0.5}
  - {name: "coil B alone: into reverse stroke", signal: pump_displacement_ratio, below: -0.3, after: edc_b.short, seen_within_s: 1}
  - {name: barely backwards, signal: velocity, never_below: -0.1}
  - {name: at rest, at_rest: true, after: edc_b.short, within_s: 1}
  - {name: the engine stalls, signal: engine_stalled, equals: true, after: edc_b.short, seen_within_s: 1.5}
  - {name: the run ends stalled, status: stalled}
  # The DTC (the CAN bridge's DTC table: SPN 520193 FMI 6, EDC coil B short; 0.2 s on debounce, a
  # DM1 at once on a change): active within 0.5 s and as long as the fault lasts (to the end).
  - {name: DM1 SPN 520193 FMI 6, dtc: {spn: 520193, fmi: 6}, after: edc_b.short, within_s: 0.5}
