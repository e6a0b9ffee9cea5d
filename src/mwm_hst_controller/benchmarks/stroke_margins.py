"""The stroke monitor's margin in the shipped scenarios: no false trip, and by how much.

    python src/mwm_hst_controller/benchmarks/stroke_margins.py [--faults] [NAME ...]

Runs every shipped scenario (``mwm-sim list``; or the NAMEs) offline in both drive modes
(``--faults``: the shipped fault suite instead, each in its own mode) with the built-in
controller, and prints per run the stroke monitor's trips (``ctl_stroke_fault`` of the time
series) and the largest deviation of each unit from its servo model beside the baseline, the
trip band ``stroke.band``: the pump's ``max |measured - model|``, the motor's ``max (model -
measured)`` (only a motor BELOW its model counts). The deviations are those of a
:class:`StrokeMonitor` replayed over the recorded commands and (sensor-read) displacements, the
very code the controller runs. Needs the installed workspace (``source
ros2_ws/install/setup.bash``).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

from mwm_common.faults import SensorFaults
from mwm_cycles.cycles.runner import MachineConfig, run_scenario
from mwm_cycles.cycles.scenario import load_scenario, shipped_dir, shipped_names
from mwm_hst_controller.control.signals import PlantFeedback
from mwm_hst_controller.control.stroke import StrokeMonitor

CURRENTS = ("pump_current_a", "pump_current_b", "motor_current")


def replay(cols: dict[str, list[Any]], cfg: MachineConfig) -> tuple[float, float]:
    """(max |pump - model|, max (motor model - motor))
    of a StrokeMonitor fed the recorded run (the displacements as the sensors read them)."""
    p = cfg.controller_params(cfg.plant_params())
    mon = StrokeMonitor(p.stroke, p.edc, p.d8)
    faults = SensorFaults()
    pump_max = motor_below = 0.0
    n = len(cols["t"])
    keys = list(cols)
    for k in range(n):
        row = {key: cols[key][k] for key in keys}
        text = str(row.get("active_faults") or "")
        if text:
            readings, _ = faults.apply(text, row, round(float(row["sim_time"]) / 0.01))
            row.update(readings)
        pump, motor = row["pump_displacement_ratio"], row["motor_displacement_ratio"]
        fb = PlantFeedback(
            engine_speed=row["engine_speed"],
            velocity=row["velocity"],
            engine_stalled=bool(row["engine_stalled"]),
            pump_ratio=pump,
            motor_ratio=motor,
        )
        mon.check(float(row["t"]), fb)
        pm, mm = (u.model for u in mon._units)
        if pm is not None and math.isfinite(pump):
            pump_max = max(pump_max, abs(pump - pm))
        if mm is not None and math.isfinite(motor):
            motor_below = max(motor_below, mm - motor)
        mon.commanded(*(row[f"cmd_{k}"] for k in CURRENTS))
    return pump_max, motor_below


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*")
    ap.add_argument("--faults", action="store_true", help="the shipped fault suite")
    a = ap.parse_args(argv)
    cfg = MachineConfig()
    sp = cfg.controller_params(cfg.plant_params()).stroke
    if a.faults:
        d = shipped_dir() / "faults"
        skip = ("suite", "drive")
        names = a.names or sorted(p.stem for p in d.glob("*.yaml") if p.stem not in skip)
        runs = [(str(d / f"{n}.yaml"), None) for n in names]
    else:
        names = a.names or shipped_names()
        runs = [(n, m) for n in names for m in ("normal", "optimal")]
    print(f"baseline: the trip band stroke.band = {sp.band:g} (debounce {sp.debounce_s:g} s)")
    head = ("scenario", "mode", "trips", "pump |dev|", "motor below", "status")
    print("{:38s} {:8s} {:>5s} {:>10s} {:>11s} {:>10s}".format(*head))
    t0 = time.perf_counter()
    false_trips = 0
    for name, mode in runs:
        sc = load_scenario(name)
        res = run_scenario(sc, mode, cfg)
        cols = res.columns
        sf = cols["ctl_stroke_fault"]
        trips = sum(1 for k, why in enumerate(sf) if why and (k == 0 or not sf[k - 1]))
        pump, motor = replay(cols, cfg)
        label = Path(name).stem
        print(f"{label:38s} {res.drive_mode:8s} {trips:5d} {pump:10.4f} {motor:11.4f} {res.status}")
        if not a.faults and trips:
            false_trips += trips
    print(f"{len(runs)} runs in {time.perf_counter() - t0:.0f} s; false trips: {false_trips}")
    return 1 if false_trips else 0


if __name__ == "__main__":
    sys.exit(main())
