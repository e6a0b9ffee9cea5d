#!/usr/bin/env python3
"""Benchmark of the plant kernel: cost per step, real-time factor, batch throughput.

    python src/mwm_plant/benchmarks/bench_plant.py [--seconds 300] [--batch 512]

Prints (targets of issue #3): the cost of one 1 ms step and the real-time factor of a
300 s machine-time run of one machine on one core (target >= 100x), the Python overhead of
Plant.advance(0.01) as the plant node calls it every 10 ms tick, and the batch mode
(many parameter variants at once, numba-parallel over the rows; target >= 1e6
machine-steps/s on this 2-core machine), and the fault-injection overhead on the plant tick
(advance(0.01) + state() with no fault, one and every physical fault active, side by side).
Compilation is excluded (done once, cached).
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from mwm_plant.physics import Plant, load_params, pack
from mwm_plant.physics import layout as L
from mwm_plant.physics.kernel import init_state, run, run_batch

RPM = math.pi / 30.0


def drive_cycle(pl: Plant, seconds: float) -> float:
    """A 300 s cycle of kick-downs, secondary regulation, shifts, braking and reversal."""
    t0 = time.perf_counter()
    phases = [
        dict(
            pump_current_a=0.82,
            pump_current_b=0.0,
            engine_speed_request=2400 * RPM,
            motor_current=0.0,
            gear_request=1,
            brake_torque_front=0.0,
            brake_torque_rear=0.0,
        ),
        dict(motor_current=0.594),
        dict(gear_request=2),
        dict(pump_current_a=0.45, motor_current=0.0),
        dict(pump_current_a=0.0, brake_torque_front=6000.0, brake_torque_rear=6000.0),
        dict(brake_torque_front=0.0, brake_torque_rear=0.0, gear_request=1, pump_current_b=0.8),
        dict(pump_current_b=0.0, brake_torque_front=5000.0, brake_torque_rear=5000.0),
    ]
    seg = seconds / (len(phases) * 4)
    for _ in range(4):
        for ph in phases:
            pl.set_command(**ph)
            pl.advance(seg)
    return time.perf_counter() - t0


# every physical fault at once (engine.stall left out: it would stop the machine, a different
# operating point; its cost is that of any fault set)
ALL_PHYSICAL = (
    "edc_a.short;edc_b.open;d8.open;pump_servo.stuck;motor_servo.stuck;leakage.factor=5;"
    "relief.drift=-1e7;charge.lost=0.5;engine.derate=50"
)
FAULT_SETS = (("no fault", ""), ("1 fault", "leakage.factor=5"), ("all physical", ALL_PHYSICAL))


def fault_overhead(params: dict[str, float], ticks: int = 1000, rounds: int = 5) -> None:
    """The plant node's tick (advance(0.01) + state()) with 0, 1 and all physical faults:
    interleaved rounds, the best of each (the least disturbed by other load)."""
    plants = {}
    for name, faults in FAULT_SETS:
        pl = Plant(params)
        pl.set_command(pump_current_a=0.7, engine_speed_request=2000 * RPM, gear_request=1)
        pl.set_environment(faults=faults)
        pl.advance(0.5)
        plants[name] = pl
    best = dict.fromkeys(plants, math.inf)
    for _ in range(rounds):
        for name, pl in plants.items():
            t0 = time.perf_counter()
            for _ in range(ticks):
                pl.advance(0.01)
                pl.state()
            best[name] = min(best[name], (time.perf_counter() - t0) / ticks)
    base = best["no fault"]
    cells = ", ".join(
        f"{name} {us * 1e6:.1f} us ({(us - base) * 1e6:+.1f})" for name, us in best.items()
    )
    print(f"  fault injection, plant tick advance(0.01) + state(): {cells}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=300.0, help="machine time of the run [s]")
    ap.add_argument("--batch", type=int, default=512, help="machines in the batch run")
    ap.add_argument("--batch-seconds", type=float, default=20.0)
    a = ap.parse_args()

    params = load_params()
    pl = Plant(params)
    pl.advance(0.1)  # compile / load the cache
    drive_cycle(Plant(params), 7.0)
    pl = Plant(params)
    wall = drive_cycle(pl, a.seconds)
    steps = round(a.seconds / pl.dt)
    print(
        f"single machine: {a.seconds:.0f} s machine time, {steps} steps of {pl.dt * 1e3:.1f} ms "
        f"in {wall:.3f} s wall"
    )
    print(f"  cost per step       {wall / steps * 1e6:.3f} us")
    print(f"  real-time factor    {a.seconds / wall:.0f} x (target >= 100 x)")

    # the node's per-tick call: advance(0.01) + state()
    pl = Plant(params)
    pl.set_command(pump_current_a=0.7, engine_speed_request=2000 * RPM)
    n = 2000
    t0 = time.perf_counter()
    for _ in range(n):
        pl.advance(0.01)
    t1 = time.perf_counter()
    for _ in range(n):
        pl.state()
    t2 = time.perf_counter()
    print(
        f"  plant node tick: advance(0.01) {((t1 - t0) / n) * 1e6:.1f} us, "
        f"state() {((t2 - t1) / n) * 1e6:.1f} us (of a 10 ms period)"
    )

    fault_overhead(params)

    # batch: parameter variants (mass and PCOR setting vary), all driving
    nb = a.batch
    base = pack(params)
    P = np.tile(base, (nb, 1))
    P[:, L.P_B_M] = np.linspace(6000.0, 9000.0, nb)
    X = np.zeros((nb, L.NX))
    U = np.zeros((nb, L.NU))
    Y = np.zeros((nb, L.NY))
    for i in range(nb):
        init_state(X[i], P[i])
    U[:, L.U_IA] = 0.7
    U[:, L.U_WREQ] = 2000 * RPM
    U[:, L.U_C1], U[:, L.U_C2], U[:, L.U_C3] = 0.857, 33.822, 0.347
    U[:, L.U_FR] = 0.05
    U[:, L.U_PARK_REL] = 1.0  # park brake released: driving
    run_batch(X, U, P, Y, 10)  # compile
    nsteps = round(a.batch_seconds / base[L.P_DT])
    t0 = time.perf_counter()
    run_batch(X, U, P, Y, nsteps)
    wall = time.perf_counter() - t0
    total = nb * nsteps
    assert np.all(np.isfinite(X))
    print(f"batch: {nb} machines x {nsteps} steps on {os.cpu_count()} cores in {wall:.3f} s")
    print(f"  throughput          {total / wall:.3e} machine-steps/s (target >= 1e6)")
    # single-core reference of the same kernel
    x1, y1 = X[0].copy(), Y[0].copy()
    t0 = time.perf_counter()
    run(x1, U[0], P[0], y1, nsteps)
    w1 = time.perf_counter() - t0
    print(f"  one core, one row   {nsteps / w1:.3e} machine-steps/s")


if __name__ == "__main__":
    main()
