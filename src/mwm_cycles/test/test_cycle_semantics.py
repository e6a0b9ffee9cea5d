"""Cycle semantics of Mode B from the recorded time series: where the loading force and the
payload act, the stops at the marks, the travel directions; and the runner's tick order."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from typing import Any

import pytest

from mwm_common.lockstep import tick_time
from mwm_cycles.cycles.operator import ScenarioDriver
from mwm_cycles.cycles.runner import RunResult, run_scenario
from mwm_cycles.cycles.scenario import load_scenario

TOL = 0.5  # [m] stop tolerance of the issue


@pytest.fixture(scope="module", params=["normal", "optimal"])
def mode_b(request: pytest.FixtureRequest) -> Iterator[RunResult]:
    res = run_scenario(load_scenario("mode_b"), request.param)
    assert res.completed, res.status
    yield res


def rows(res: RunResult) -> list[dict[str, Any]]:
    c = res.columns
    keys = list(c)
    return [dict(zip(keys, vals, strict=True)) for vals in zip(*c.values(), strict=True)]


def test_loading_force_only_on_the_last_two_metres_of_the_first_leg(mode_b: RunResult) -> None:
    rs = rows(mode_b)
    sent = [r for r in rs if r["env_loading_force"] > 0.0]
    assert sent, "the loading force was never applied"
    # what the driver publishes: exactly route positions 13 <= s < 15, first segment only
    assert all(r["env_loading_force"] == 2000.0 for r in sent)
    assert all(13.0 <= r["route_s"] < 15.0 and r["segment"] == 0 for r in sent)
    # what the plant applied (one tick later): forward leg, plant position 13 .. 15 (+ tolerance)
    acting = [r for r in rs if r["loading_force"] > 0.0]
    assert min(r["position"] for r in acting) >= 13.0
    assert max(r["position"] for r in acting) <= 15.0 + TOL
    assert all(r["segment"] == 0 or (r["segment"] == 1 and r["phase"] != "drive") for r in acting)
    # every tick on 13.05 .. 14.9 m of the first leg had it
    inside = [r for r in rs if r["segment"] == 0 and 13.05 <= r["position"] <= 14.9]
    assert inside and all(r["loading_force"] == 2000.0 for r in inside)
    # the work done against it: 2000 N over (about) 2 m
    assert mode_b.summary["energy_kj"]["loading_work"] == pytest.approx(4.0, abs=0.3)


def test_payload_only_from_15_to_45_m_of_path(mode_b: RunResult) -> None:
    rs = rows(mode_b)
    sent = [r for r in rs if r["env_payload_mass"] > 0.0]
    assert all(15.0 <= r["route_s"] < 45.0 for r in sent)
    carried = [r for r in rs if r["payload_mass"] > 0.0]
    assert all(r["payload_mass"] == 500.0 for r in carried)
    assert min(r["distance"] for r in carried) >= 15.0 - TOL
    assert max(r["distance"] for r in carried) <= 45.0 + TOL
    # all the way between the marks it is on; before and after it is off
    assert all(r["payload_mass"] == 500.0 for r in rs if 15.0 + TOL < r["distance"] < 45.0 - TOL)
    assert all(r["payload_mass"] == 0.0 for r in rs if r["distance"] < 15.0 - TOL)
    assert all(r["payload_mass"] == 0.0 for r in rs if r["distance"] > 45.0 + TOL)
    assert all(r["total_mass"] == 7500.0 for r in carried)


def test_stops_within_half_a_metre_and_directions(mode_b: RunResult) -> None:
    stops = mode_b.stops
    assert [round(st.mark_m, 6) for st in stops] == [15.0, 30.0, 45.0, 60.0]
    assert all(abs(st.error_m) <= TOL for st in stops)
    rs = rows(mode_b)
    for seg, sign in ((0, 1), (1, -1), (2, 1), (3, -1)):
        v = [r["velocity"] for r in rs if r["segment"] == seg]
        assert sign * max(v, key=abs) > 0.5, seg  # drove in its direction
        assert all(sign * x > -0.05 for x in v), seg  # never against it
    # the machine ends where it started (forward 15, back 15, forward 15, back 15)
    assert abs(rs[-1]["position"]) <= 2 * TOL
    # dwell (loading / unloading) at standstill with the brake down
    dwell = [r for r in rs if r["phase"] == "dwell"]
    assert dwell and all(abs(r["velocity"]) < 0.05 and r["op_brake_pedal"] == 1.0 for r in dwell)


def test_mode_inputs(mode_b: RunResult) -> None:
    c = mode_b.columns
    if mode_b.drive_mode == "normal":
        assert max(c["op_accelerator_pedal"]) > 0.7 and max(c["op_joystick"]) == 0.0
        assert not any(c["op_work_mode"])
    else:
        assert max(c["op_joystick"]) > 0.7 and max(c["op_accelerator_pedal"]) == 0.0
        # gear 1 in the optimal mode: work mode on (automatic shift blocked) until the end
        assert all(w for w, ph in zip(c["op_work_mode"], c["phase"], strict=True) if ph != "done")
    # demanded engine speed at most 2000 rpm (Table 6.2), on the operator's lever scale
    assert max(c["ctl_engine_speed_demand"]) * 30 / 3.141592653589793 <= 2000.0 + 1e-6
    assert set(c["gear"]) == {1}


def test_events_follow_the_environment_order_of_the_lockstep_contract() -> None:
    """The runner applies the environment computed from state(t_k) before advancing from t_k:
    replaying the recorded states through a fresh driver gives the recorded environment."""
    sc = load_scenario("mode_b")
    res = run_scenario(sc, "normal")
    drv = ScenarioDriver(sc)
    c = res.columns
    state_keys = [k for k in c if not k.startswith(("op_", "env_", "cmd_", "ctl_", "energy_"))]
    for k in range(len(c["t"])):
        st = {key: c[key][k] for key in state_keys}
        step = drv.step(tick_time(k), st)
        assert step.env.loading_force == c["env_loading_force"][k]
        assert step.env.payload_mass == c["env_payload_mass"][k]
        assert step.op.brake_pedal == c["op_brake_pedal"][k]
    assert drv.status == "completed"


def test_without_work_events_the_fuel_changes_little() -> None:
    """6.4: "An influence of the loading and weight increase was minimal"."""
    sc = load_scenario("mode_b")
    bare = dataclasses.replace(sc, events=())
    with_ev = run_scenario(sc, "normal", record=False).summary
    without = run_scenario(bare, "normal", record=False).summary
    assert with_ev["fuel_l"] == pytest.approx(without["fuel_l"], rel=0.05)
    assert with_ev["fuel_l"] > without["fuel_l"]
