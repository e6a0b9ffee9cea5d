"""mwm-graph's progress line from the scenario driver's diagnostic values (offline)."""

from __future__ import annotations

from mwm_bringup.progress import ProgressLine

VALUES = {
    "scenario": "mode_b",
    "machine_time_s": "12.340",
    "segment": "2",
    "segments": "6",
    "segment_name": "2 loading",
    "phase": "dwell",
    "route_m": "12.4",
}


def test_first_line_has_no_rate_then_the_rate_over_the_interval() -> None:
    p = ProgressLine()
    assert p.line(VALUES, 5.2) == (
        "mwm-graph: 5 s: machine time 12.3 s, segment 2/6 '2 loading' (dwell), route 12.4 m"
    )
    # 10.2 s more machine time in 5.1 s wall: 2.0 x real time
    later = {**VALUES, "machine_time_s": "22.540", "segment": "3", "segment_name": "3 reverse"}
    later |= {"phase": "drive", "route_m": "8.0"}
    assert p.line(later, 10.3) == (
        "mwm-graph: 10 s: machine time 22.5 s (2.0 x real time), segment 3/6 '3 reverse' "
        "(drive), route 8.0 m"
    )


def test_before_the_driver_has_stepped_it_says_what_it_waits_for() -> None:
    p = ProgressLine()
    waiting = (
        "mwm-graph: 5 s: waiting for the first machine state (the nodes start; a first run "
        "compiles the plant's kernel)"
    )
    assert p.line(None, 5.0) == waiting
    assert p.line({"machine_time_s": "", "segments": "6"}, 5.0) == waiting
    assert p.line({"machine_time_s": "n/a"}, 5.0) == waiting
    # the first line with a machine time has no rate: there is no earlier one
    assert p.line({"machine_time_s": "1.000"}, 10.0) == "mwm-graph: 10 s: machine time 1.0 s"


def test_values_of_an_older_driver_give_the_machine_time_only() -> None:
    assert ProgressLine().line({"machine_time_s": "3.000"}, 5.0) == (
        "mwm-graph: 5 s: machine time 3.0 s"
    )
