"""Loss of the commander on a 25 % grade, over CAN: the machine must end held.

Two machines run at once in real time (own namespaces, own python-can-remote hubs): plant_node
on a 25 % grade (slope 0.2450 rad: atan(0.25) = 0.24498), can_bridge_node and an ECU in this
process that knows only the DBC frames (TSC1 + HCMD1 every 10 ms, HCMD2 every 20 ms with the
park brake released). Both machines drive uphill; then

* machine ``silent``: the ECU falls silent -> the bridge's HCMD1 timeout -> its safe command
  (0 mA, park brake applied);
* machine ``killed``: can_bridge_node is SIGKILLed -> the plant's own watchdog (no command for
  command_timeout_s) -> currents 0, park brake applied.

Each must stay within 1 cm of the point where it came to rest for 10 s of machine time (the 60 s
hold of the physics: src/mwm_plant/test/test_park_brake.py; without
a park brake the machine crept back 0.14 m in 10 s here, issue 11). Afterwards the ECU of
``silent`` drives again and sends an emergency stop: 0 mA with 25 kN m on both axles, above the
plant's brake limit; the plant must apply its maximum brake torque (not reject the command) and
the machine must stop.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import pytest
from helpers.procs import DomainIdAllocator, ManagedProcess, ProcessGroup, ros_environment
from helpers.workspace import Workspace

SLOPE = 0.2450  # rad, 25 % grade
HOLD_S = 10.0  # s of machine time (the wiring; the physics' 60 s hold is tested offline)
CREEP_LIMIT = 0.01  # m
ESTOP_NM = 25000.0  # N m per axle, above the plant's limit
ECU_SA = 0x27


class Ecu(threading.Thread):
    """A minimal ECU: sends frames by the DBC at J1939 periods; ``mode`` drive/silent/estop."""

    def __init__(self, url: str, dbc: str) -> None:
        super().__init__(daemon=True)
        import can

        from mwm_can_bridge.j1939.codec import J1939Codec

        self.codec = J1939Codec(dbc)
        self.bus = can.Bus(interface="remote", channel=url)
        self.mode = "silent"
        self.stop = threading.Event()

    def _send(self, name: str, values: dict[str, Any], dest: int | None = None) -> None:
        import can

        fid, data = self.codec.encode(name, values, source=ECU_SA, destination=dest)
        self.bus.send(can.Message(arbitration_id=fid, data=data, is_extended_id=True))

    def run(self) -> None:
        k = 0
        nxt = time.monotonic()
        while not self.stop.is_set():
            mode = self.mode
            if mode != "silent":
                edc = 750.0 if mode == "drive" else 0.0
                brake = ESTOP_NM if mode == "estop" else 0.0
                self._send("TSC1", {"EngOverrideCtrlMode": 1, "EngRqedSpeed_SpeedLimit": 1800}, 0)
                self._send("HCMD1", {"EdcCurrentA": edc, "EdcCurrentB": 0, "D8Current": 320}, 3)
                if k % 2 == 0:
                    self._send(
                        "HCMD2",
                        {
                            "BrakeTorqueFrontRq": brake,
                            "BrakeTorqueRearRq": brake,
                            "DiffLockRq": 0,
                            "ParkBrakeReleaseRq": 1,  # the e-stop must come from the brakes
                        },
                    )
            k += 1
            nxt += 0.010
            self.stop.wait(max(0.0, nxt - time.monotonic()))
        self.bus.shutdown()


@dataclass
class Machine:
    name: str
    ns: str
    hub: Any
    plant: ManagedProcess
    bridge: ManagedProcess
    probe: Any
    ecu: Ecu
    spin: threading.Thread
    marks: dict[str, float] = field(default_factory=dict)  # event -> machine time

    def states(self) -> list[Any]:
        return list(self.probe.states)

    def now(self) -> float:
        st = self.probe.states
        return st[-1].sim_time if st else -1.0

    def wait(self, cond: Any, timeout: float, what: str) -> None:
        end = time.monotonic() + timeout
        while not cond():
            if time.monotonic() > end:
                raise TimeoutError(f"{self.name}: {what} not within {timeout} s")
            time.sleep(0.02)


def rest_point(states: list[Any], t0: float) -> Any:
    """First state after machine time ``t0`` at which the uphill motion has ended."""
    for st in states:
        if st.sim_time > t0 and st.velocity <= 0.0:
            return st
    return None


def hold_figures(states: list[Any], t0: float) -> dict[str, float]:
    rest = rest_point(states, t0)
    assert rest is not None, "the machine never came to rest"
    window = [s for s in states if rest.sim_time <= s.sim_time <= rest.sim_time + HOLD_S]
    creep = max(abs(s.position - rest.position) for s in window)
    return {
        "t_rest": rest.sim_time - t0,
        "x_rest": rest.position,
        "span": window[-1].sim_time - rest.sim_time,
        "creep": creep,
        "drift_end": window[-1].position - rest.position,
        "park_applied_end": float(window[-1].park_brake_applied),
        "park_torque_end": window[-1].park_brake_torque,
    }


@pytest.fixture(scope="module")
def grade_run(workspace: Workspace, domain_ids: DomainIdAllocator) -> Iterator[dict[str, Any]]:
    from helpers.ros_probe import RosProbe
    from helpers.workspace import require_sourced_workspace

    from mwm_can_bridge.hub import CanHub

    require_sourced_workspace()
    plant_exe = workspace.executable("mwm_plant", "plant_node")
    bridge_exe = workspace.executable("mwm_can_bridge", "can_bridge_node")
    dbc = str(workspace.install / "mwm_can_bridge" / "share" / "mwm_can_bridge" / "dbc")
    dbc += "/mwm_j1939.dbc"
    domain = domain_ids.acquire()
    group = ProcessGroup(env=ros_environment(domain))
    machines: dict[str, Machine] = {}
    results: dict[str, Any] = {}
    try:
        for name in ("silent", "killed"):
            ns = f"/grade_{name}"
            hub = CanHub().start()
            plant = group.spawn(
                [str(plant_exe), "--ros-args", "-r", f"__ns:={ns}"]
                + ["-p", f"environment.slope_rad:={SLOPE}"],
                name=f"plant_{name}",
            )
            bridge = group.spawn(
                [str(bridge_exe), "--ros-args", "-r", f"__ns:={ns}"]
                + ["-p", "interface:=remote", "-p", f"channel:={hub.url}"],
                name=f"bridge_{name}",
            )
            probe = RosProbe(domain, ns=ns, name=f"probe_{name}")
            spin = threading.Thread(target=probe.executor.spin, daemon=True)
            spin.start()
            ecu = Ecu(hub.url, dbc)
            ecu.start()
            machines[name] = Machine(name, ns, hub, plant, bridge, probe, ecu, spin)
        for m in machines.values():
            m.plant.wait_for_line("ready", timeout=60)
            m.bridge.wait_for_line("J1939 bridge on", timeout=60)
            # the bridge's safe command (no HCMD1 yet) reaches the probe: DDS is matched
            m.wait(lambda m=m: m.probe.commands and m.probe.states, 30, "discovery")
        for m in machines.values():
            m.ecu.mode = "drive"
        for m in machines.values():
            m.wait(lambda m=m: m.now() > 0 and m.states()[-1].velocity > 0.5, 30, "driving up")
            m.marks["moving"] = m.now()
        for m in machines.values():  # 2 s more uphill
            m.wait(lambda m=m: m.now() > m.marks["moving"] + 2.0, 10, "2 s uphill")
        # the commander goes away while driving uphill
        m = machines["silent"]
        m.marks["lost"] = m.now()
        m.ecu.mode = "silent"
        k = machines["killed"]
        k.marks["lost"] = k.now()
        os.killpg(k.bridge.pid, signal.SIGKILL)
        for m in machines.values():
            m.wait(lambda m=m: rest_point(m.states(), m.marks["lost"]) is not None, 20, "rest")
        for m in machines.values():
            rest = rest_point(m.states(), m.marks["lost"])
            m.wait(
                lambda m=m, r=rest: m.now() >= r.sim_time + HOLD_S + 0.05, 90, f"{HOLD_S:g} s hold"
            )
            results[m.name] = hold_figures(m.states(), m.marks["lost"])
        s = machines["silent"]
        results["silent_last_command"] = s.probe.commands[-1]
        # emergency stop over CAN while driving
        s.ecu.mode = "drive"
        t_drive = s.now()
        s.wait(
            lambda: s.now() > t_drive + 2.0 and s.states()[-1].velocity > 0.5, 30, "driving again"
        )
        s.marks["estop"] = s.now()
        results["estop_v0"] = s.states()[-1].velocity
        results["estop_plant_diag0"] = s.probe.last_diag("plant")
        s.ecu.mode = "estop"
        s.wait(lambda: s.now() >= s.marks["estop"] + 4.0, 20, "e-stop")
        time.sleep(1.1)  # one more plant diagnostics message
        results["estop_plant_diag1"] = s.probe.last_diag("plant")
        results["estop_states"] = [x for x in s.states() if x.sim_time >= s.marks["estop"]]
        results["estop_commands"] = list(s.probe.commands[-50:])
        yield results
    finally:
        for m in machines.values():
            m.ecu.stop.set()
        group.stop_all()
        for m in machines.values():
            m.ecu.join(2)
            m.probe.close()
            m.hub.stop()
        domain_ids.release(domain)
        if group.processes:
            print(group.report())


def _assert_held(name: str, r: dict[str, float]) -> None:
    """The machine held for the whole HOLD_S within CREEP_LIMIT, the park brake applied."""
    print(
        f"{name}: at rest {r['t_rest']:.2f} s after the loss, creep max {1000 * r['creep']:.2f} mm"
        f" over {r['span']:.1f} s (drift at the end {1000 * r['drift_end']:.2f} mm), park brake "
        f"applied={bool(r['park_applied_end'])} {r['park_torque_end']:.0f} N m"
    )
    assert r["span"] >= HOLD_S - 0.02
    assert r["creep"] <= CREEP_LIMIT, r
    assert r["park_applied_end"] == 1.0 and r["park_torque_end"] > 0.0, r


def test_ecu_silent_on_a_25pct_grade_holds(grade_run: dict[str, Any]) -> None:
    _assert_held("ECU silent", grade_run["silent"])
    cmd = grade_run["silent_last_command"]  # the bridge's safe command
    assert (cmd.pump_current_a, cmd.pump_current_b, cmd.motor_current) == (0.0, 0.0, 0.0)
    assert cmd.park_brake_release is False


def test_bridge_killed_on_a_25pct_grade_holds(grade_run: dict[str, Any]) -> None:
    _assert_held("bridge killed", grade_run["killed"])


def test_emergency_stop_over_can_applies_the_maximum_brake(grade_run: dict[str, Any]) -> None:
    from mwm_plant.physics.params import defaults

    t_max = defaults()["wheels.max_brake_torque_nm"]  # the plant's limit, not a copy
    assert ESTOP_NM > t_max  # the request is over-range
    cmds = grade_run["estop_commands"]
    # the bridge passes the request through (also its safe commands after a timeout keep it)
    assert all(c.brake_torque_front == c.brake_torque_rear == ESTOP_NM for c in cmds), cmds
    states = grade_run["estop_states"]
    t0 = states[0].sim_time
    v0 = grade_run["estop_v0"]
    stop = next((s for s in states if abs(s.velocity) < 0.01), None)
    assert stop is not None, [(s.sim_time - t0, s.velocity) for s in states[::20]]
    peak_f = max(s.front_brake_torque for s in states)
    peak_r = max(s.rear_brake_torque for s in states)
    d0, d1 = grade_run["estop_plant_diag0"], grade_run["estop_plant_diag1"]
    print(
        f"e-stop from {v0:.2f} m/s: stopped after {stop.sim_time - t0:.2f} s; service brake "
        f"torque peak front/rear {peak_f:.0f}/{peak_r:.0f} N m (plant maximum {t_max:.0f}); "
        f"plant rejected_commands {d0.get('rejected_commands')} -> {d1.get('rejected_commands')}"
    )
    # the over-range request is saturated, not rejected: the plant takes every command and
    # its service brakes act (a rejected command left them at 0 N m, and only the watchdog's
    # park brake stopped the machine)
    assert d0.get("rejected_commands") == d1.get("rejected_commands"), (d0, d1)
    assert 0.5 * t_max < peak_f <= t_max * (1 + 1e-9), peak_f
    assert 0.5 * t_max < peak_r <= t_max * (1 + 1e-9), peak_r
    after = [s for s in states if s.sim_time >= stop.sim_time + 0.5]
    assert after, "too short after the stop"
    v_max = max(abs(s.velocity) for s in after)
    assert v_max < 0.01, v_max  # it stays stopped
