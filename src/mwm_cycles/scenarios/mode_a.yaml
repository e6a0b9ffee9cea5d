# Mode A: transport to the workstation, uphill and downhill (thesis 5.1 Figure 5.1, 6.3,
# Table 6.1). The thesis only draws the route; this is ours (README "The Mode A route"):
#
#   path   0 - 100 m  flat          field road (dry)
#        100 - 250 m  uphill   8 %
#        250 - 300 m  flat (crest)
#        300 - 450 m  downhill 8 %
#        450 - 500 m  flat, stop at the workstation mark (500 m)
#
# Unloaded. Demanded engine speed `rpm` (accelerator pedal in the normal mode, joystick in the
# optimal mode). Normal mode: the operator shifts to second gear 4 s after starting off (the
# thesis: "a change of speed gear in 4th second"); optimal mode: the automatic shift.
# mode_a_1500 ... mode_a_2200 extend this file with their rpm.
name: mode_a
title: "Mode A transport uphill/downhill, $rpm rpm (Table 6.1)"
description: >
  500 m on a dry field road: 100 m flat, 150 m uphill at 8 %, 50 m flat, 150 m downhill at 8 %,
  50 m flat to the stop mark; unloaded, demanded engine speed constant.
parameters:
  rpm: 2000
drive_mode: normal
surface: field_path_dry
time_limit_s: 900
segments:
  - {name: flat start, length_m: 100, slope_pct: 0, engine_speed_rpm: $rpm, gear: auto,
     shift_at_s: 4}
  - {name: uphill 8 %, length_m: 150, slope_pct: 8, engine_speed_rpm: $rpm, gear: auto,
     shift_at_s: 4}
  - {name: crest, length_m: 50, slope_pct: 0, engine_speed_rpm: $rpm, gear: auto, shift_at_s: 4}
  - {name: downhill 8 %, length_m: 150, slope_pct: -8, engine_speed_rpm: $rpm, gear: auto,
     shift_at_s: 4}
  - {name: flat to the workstation, length_m: 50, slope_pct: 0, engine_speed_rpm: $rpm,
     gear: auto, shift_at_s: 4, stop: true}
