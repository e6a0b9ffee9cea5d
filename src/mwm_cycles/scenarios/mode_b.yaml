# Mode B: working on the workstation, load-and-carry (thesis 5.1 Figure 5.1, 6.4 Table 6.2).
#   1 forward 15 m to the heap (the last 2 m against the 2000 N loading force), 2 loading,
#   3 reverse 15 m, 4 forward 15 m to the unloading point, 5 unloading, 6 reverse 15 m.
#   The +500 kg payload is on from the loading (path 15 m) to the unloading (path 45 m).
name: mode_b
title: "Mode B load-and-carry (Table 6.2)"
description: >
  Field road, first gear, demanded engine speed at most 2000 rpm (accelerator pedal in the
  normal mode, joystick in the optimal mode, work mode on: no automatic shift). Loading force
  2000 N over the last 2 m of the first 15 m forward drive (path 13-15 m), payload +500 kg from
  the loading to the unloading (path 15-45 m). Stops at the marks with the service brakes.
drive_mode: normal
surface: field_path_dry
time_limit_s: 300
thesis: {table: "6.2", row: mode_b}
segments:
  - name: forward to the heap, load
    length_m: 15
    direction: forward
    engine_speed_rpm: 2000
    gear: 1
    stop: true
    dwell_s: 3          # 2 loading (the thesis' step numbers)
  - name: reverse with the load
    length_m: 15
    direction: reverse
    engine_speed_rpm: 2000
    gear: 1
    stop: true
  - name: forward to the dump, unload
    length_m: 15
    direction: forward
    engine_speed_rpm: 2000
    gear: 1
    stop: true
    dwell_s: 3          # 5 unloading
  - name: reverse back to the start
    length_m: 15
    direction: reverse
    engine_speed_rpm: 2000
    gear: 1
    stop: true
events:
  - name: loading (digging into the heap)
    loading_force_n: 2000
    from_m: 13
    to_m: 15
  - name: soil on the forks
    payload_kg: 500
    from_m: 15
    to_m: 45
