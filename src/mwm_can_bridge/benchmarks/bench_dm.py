#!/usr/bin/env python3
"""Bus load of DM1 traffic (J1939-73, with BAM for more than one DTC) beside the normal traffic.

    bash ros2_ws/setup.sh && source ros2_ws/install/setup.bash
    python src/mwm_can_bridge/benchmarks/bench_dm.py [--seconds 10] [--bitrate 250000]

The real bridge core (``J1939Bridge``, ECU mode, default periods) runs in this process on a
simulated clock (1 ms polls, machine_state at 100 Hz, operator_input known so OPI1 is sent) and
every frame it sends is kept. The ECU's command traffic (TSC1 + HCMD1 10 ms, TC1 50 ms, HCMD2
20 ms) is added at its nominal periods. Each frame is counted with its exact length
(``busload.frame_bits``: real CRC-15 and bit stuffing) and also fed to the bridge's own
``BusLoadMeter`` (nominal bits + 10 %, what the live ``bus_load_percent`` shows).

Cases, side by side in one run: the baseline (the same traffic with the DM1 / TP frames taken
out), then DM1 with 0, 1, 2, 5 and 10 active DTCs on the transmission CA (the engine CA sends
its "no fault" DM1 in every case). 0 and 1 DTC are single frames; 2, 5, 10 are BAM (TP.CM_BAM
+ 2, 4, 6 TP.DT packets) every 1 s. Measured after the DTCs' debounce (first 3 s skipped).
"""

from __future__ import annotations

import argparse
import sys

import can

from mwm_can_bridge.j1939 import find_default_dbc
from mwm_can_bridge.j1939.bridge import BridgeConfig, J1939Bridge, default_rx_periods
from mwm_can_bridge.j1939.busload import BusLoadMeter, frame_bits
from mwm_can_bridge.j1939.codec import J1939Codec
from mwm_can_bridge.j1939.mapping import Command, OperatorState, PlantState, command_signals

CASES: dict[int, str] = {
    0: "",
    1: "edc_a.open",
    2: "pressure_a.not_available;edc_a.open",
    5: "pressure_a.not_available;pressure_b.not_available;edc_a.open;edc_b.open;d8.open",
    # (open and short of one coil at once: a load figure, not a physical case)
    10: "pressure_a.not_available;pressure_b.not_available;pump_displacement.not_available;"
    "motor_displacement.not_available;edc_a.open;edc_a.short;edc_b.open;edc_b.short;d8.open;"
    "d8.short",
}
SETTLE = 3.0  # s


def is_dm(fid: int) -> bool:
    pf, ps = (fid >> 16) & 0xFF, (fid >> 8) & 0xFF
    return pf in (0xEC, 0xEB) or (pf == 0xFE and ps == 0xCA)


def ecu_frames(codec: J1939Codec) -> list[tuple[int, bytes, float]]:
    """The ECU's command frames (ID, data, period) at their nominal periods."""
    sig = command_signals(Command(0.7, 0.0, 0.4, 188.5, 1, 0.0, 0.0, False))
    dest = {"TSC1": 0x00, "HCMD1": 0x03, "TC1": 0x03}
    out = []
    for name, period in default_rx_periods().items():
        fid, data = codec.encode(name, sig[name], source=0x27, destination=dest.get(name))
        out.append((fid, data, period))
    return out


def run_case(codec: J1939Codec, faults: str, seconds: float, bitrate: int) -> dict[str, float]:
    frames: list[tuple[float, int, bytes]] = []
    now = [0.0]

    def send(m: can.Message) -> bool:
        frames.append((now[0], m.arbitration_id, bytes(m.data)))
        return True

    bridge = J1939Bridge(codec, BridgeConfig(bitrate=bitrate), send, rng=lambda: 0.0)
    bridge.start(0.0)
    bridge.update_operator(OperatorState(accelerator_pedal=0.4, direction=1), 0.0)
    steps = round((SETTLE + seconds) / 0.001)
    for k in range(1, steps + 1):
        t = now[0] = k * 0.001
        if k % 10 == 0:
            st = PlantState(
                sim_time=t,
                engine_speed=188.5,
                engine_torque=210.0,
                fuel_rack=0.6,
                velocity=4.1,
                pressure_a=21.0e6,
                pressure_b=1.9e6,
                pump_displacement_ratio=0.62,
                motor_displacement_ratio=0.8,
                motor_speed=210.0,
                gear=1,
                gear_target=1,
                gearbox_output_speed=70.0,
                active_faults=faults,
            )
            bridge.update_plant(st, t)
            bridge.update_operator(OperatorState(accelerator_pedal=0.4, direction=1), t)
        bridge.poll(t)
    n_dtc = len(bridge.dm.monitor.active("transmission"))
    meter_all = BusLoadMeter(bitrate, window=seconds)
    meter_base = BusLoadMeter(bitrate, window=seconds)
    bits = {"base": 0.0, "dm": 0.0}
    dm_frames = 0
    end = SETTLE + seconds
    for t, fid, data in frames:
        if t <= SETTLE:
            continue
        b = frame_bits(fid, data)
        meter_all.add(t, len(data))
        if is_dm(fid):
            bits["dm"] += b
            dm_frames += 1
        else:
            bits["base"] += b
            meter_base.add(t, len(data))
    ecu_bps = sum(frame_bits(fid, data) / p for fid, data, p in ecu_frames(codec))
    # the meter's estimate of a frame: nominal bits + 10 % of the stuffed part (busload.py)
    est = [(54 + 8 * len(d) + 13 + (54 + 8 * len(d)) // 10) / p for _, d, p in ecu_frames(codec)]
    ecu_meter = sum(est)
    return {
        "dtcs": n_dtc,
        "dm_frames_s": dm_frames / seconds,
        "dm_bps": bits["dm"] / seconds,
        "base_bps": bits["base"] / seconds + ecu_bps,
        "total_bps": (bits["base"] + bits["dm"]) / seconds + ecu_bps,
        "meter_base": meter_base.load(end) + ecu_meter / bitrate,
        "meter_total": meter_all.load(end) + ecu_meter / bitrate,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per case")
    ap.add_argument("--bitrate", type=int, default=250000)
    ap.add_argument("--dbc", default="")
    a = ap.parse_args(argv)
    codec = J1939Codec(a.dbc or find_default_dbc())
    rows = {n: run_case(codec, f, a.seconds, a.bitrate) for n, f in CASES.items()}
    base = rows[0]
    r = a.bitrate / 100.0
    print(f"\nBus load with DM1 traffic at {a.bitrate} bit/s ({a.seconds:g} s simulated per case)")
    hdr = (
        f"  {'case':22} {'DTCs':>4} {'DM frames/s':>11} {'DM bit/s':>9} {'total bit/s':>11} "
        f"{'load %':>7} {'+ vs base':>9} {'meter %':>8}"
    )
    print(hdr)
    print(
        f"  {'baseline (no DM1)':22} {'-':>4} {0:11.1f} {0:9.0f} {base['base_bps']:11.0f} "
        f"{base['base_bps'] / r:7.2f} {0:9.2f} {100 * base['meter_base']:8.2f}"
    )
    for n, row in rows.items():
        label = f"DM1, {n} DTC" + ("s" if n != 1 else "") + (" (BAM)" if n > 1 else "")
        if row["dtcs"] != n:
            print(f"  {label}: {row['dtcs']} DTCs active, expected {n}", file=sys.stderr)
            return 1
        print(
            f"  {label:22} {n:4d} {row['dm_frames_s']:11.1f} {row['dm_bps']:9.0f} "
            f"{row['total_bps']:11.0f} {row['total_bps'] / r:7.2f} "
            f"{(row['total_bps'] - base['base_bps']) / r:9.2f} {100 * row['meter_total']:8.2f}"
        )
    print(
        "  (the engine CA's no-fault DM1 is in every DM1 row; load % = exact stuffing, "
        "meter % = the bridge's live estimate)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
