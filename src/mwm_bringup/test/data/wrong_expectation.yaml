# mwm-test's own test: a correct drive judged by one expectation that is wrong on purpose.
# Driving 3 s in first gear at 1800 1/min reaches well over 0.5 m/s (the thesis' Mode A drives at
# about 2 m/s in first), so "never above 0.1 m/s" must fail; the other two hold.
name: wrong_expectation
description: A short drive with a deliberately wrong expectation (mwm-test's test).
time_limit_s: 20
segments:
  - {name: drive, duration_s: 3, engine_speed_rpm: 1800, gear: 1, stop: true}
expect:
  - {name: crawls (wrong on purpose), signal: velocity, never_above: 0.1}
  - {name: drives off, signal: velocity, above: 0.5, seen_within_s: 3}
  - {name: no stall, status: completed}
