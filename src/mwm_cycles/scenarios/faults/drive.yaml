# The drive every test of the fault suite (suite.yaml) extends: first gear, engine speed demand
# 1800 1/min (normal mode), on the flat field path. The machine is at its steady speed
# (about 1.07 m/s: the pump fully stroked) after about 1 s; the tests start their fault at
# t = 2 s, the drive goes on to t = 5 s, then the operator stops (0.3 s of standstill end it).
# Not a test itself (no expectations); the suite's tests are a few seconds of machine time each.
name: fault_drive
title: the drive of the fault suite
description: >
  First gear at 1800 1/min for 5 s, then a stop; the fault tests put their fault in at 2 s.
time_limit_s: 20
segments:
  - {name: drive, duration_s: 5, engine_speed_rpm: 1800, gear: 1}
  - {name: stop, duration_s: 0.5, engine_speed_rpm: 1800, gear: 1, stop: true}
