"""Expectations: parsing with line numbers, and verdicts on time series made by hand.

The series are 10 ms samples over 0-10 s; the fault edc_a.open is active from 5.00 s to before
8.00 s. Each verdict is worked out from the series' definition (values and times below).
"""

from __future__ import annotations

import pytest

from mwm_cycles.cycles.expect import evaluate
from mwm_cycles.cycles.scenario import ScenarioError, loads_scenario

BASE = """\
name: t
segments:
  - {duration_s: 1, pedal: 0.5}
expect:
"""


def _expect(entries: str) -> tuple:
    return loads_scenario(BASE + entries, "s.yaml").expect


def _columns() -> dict[str, list]:
    t = [round(0.01 * i, 2) for i in range(1001)]
    faults = ["edc_a.open" if 5.0 <= x < 8.0 else "" for x in t]
    # pump ratio 0.5 before the fault, 0.31 from 5.00 s to 6.09 s, 0 from 6.10 s on
    pump = [0.5 if x < 5.0 else (0.31 if x < 6.1 else 0.0) for x in t]
    # speed 2 m/s until 6 s, then falling 1 m/s^2 to rest at 8 s
    v = [2.0 if x < 6.0 else max(2.0 - (x - 6.0), 0.0) for x in t]
    slip = [0.05 if x != 7.0 else -0.2 for x in t]  # one sample of -0.2 at t = 7.00 s
    dtc = ["" if x < 5.5 else "1234:5" for x in t]
    return {
        "t": t,
        "active_faults": faults,
        "pump_displacement_ratio": pump,
        "velocity": v,
        "front_slip": slip,
        "dtc": dtc,
    }


def test_reaches_too_late_says_what_when_and_when_reached() -> None:
    (e,) = _expect(
        "  - {signal: pump_displacement_ratio, within: {of: 0, tol: 0.02}, "
        "after: edc_a.open, within_s: 0.5}\n"
    )
    (o,) = evaluate([e], _columns())
    assert not o.passed
    assert o.message == (
        "pump_displacement_ratio: expected within 0.02 of 0 from 0.5 s after edc_a.open "
        "started (t = 5.00 s), t = 5.50 s, to the end; was 0.31 at t = 5.50 s, "
        "reached it at t = 6.10 s"
    )
    assert o.t_fail == pytest.approx(5.5)
    # 1.1 s after 5.00 s is 6.10 s: the first sample at 0 -> passes; 1.09 s does not
    ok, late = _expect(
        "  - {signal: pump_displacement_ratio, within: {of: 0, tol: 0.02}, "
        "after: edc_a.open, within_s: 1.1}\n"
        "  - {signal: pump_displacement_ratio, within: {of: 0, tol: 0.02}, "
        "after: edc_a.open, within_s: 1.09}\n"
    )
    assert [o.passed for o in evaluate([ok, late], _columns())] == [True, False]


def test_at_rest_until_and_for_s() -> None:
    # at rest (|v| < 0.03) from 7.98 s on (v = 2 - (t - 6)): 2.98 s after the fault start
    a, b, c = _expect(
        "  - {at_rest: true, after: fault_start, within_s: 3}\n"
        "  - {at_rest: true, after: fault_start, within_s: 2.9}\n"
        "  - {signal: velocity, above: 1.5, for_s: 1.4}\n"
    )
    oa, ob, oc = evaluate([a, b, c], _columns())
    assert oa.passed and not ob.passed
    assert "reached it at t = 7.98 s" in ob.message
    # from 0 s for 1.4 s: v = 2 > 1.5 throughout
    assert oc.passed
    (d,) = _expect("  - {signal: velocity, above: 1.5, after: edc_a.open, until: edc_a.open:end}\n")
    (od,) = evaluate([d], _columns())
    # v = 2 - (t - 6) is 1.5 at 6.50 s: the first sample not above 1.5
    assert not od.passed and "was 1.5 at t = 6.50 s" in od.message
    assert "to edc_a.open ended (t = 8.00 s)" in od.message


def test_reaches_within_and_stays_for() -> None:
    # v = 2 - (t - 6) < 0.5 from 7.51 s (7.50: exactly 0.5), then falls to 0 and stays
    ok, late = _expect(
        "  - {signal: velocity, below: 0.5, after: fault_start, within_s: 2.6, for_s: 1}\n"
        "  - {signal: velocity, below: 0.5, after: fault_start, within_s: 2.4, for_s: 1}\n"
    )
    o_ok, o_late = evaluate([ok, late], _columns())
    assert o_ok.passed
    assert o_late.message == (
        "velocity: expected below 0.5 from 2.4 s after the first fault started (t = 5.00 s), "
        "t = 7.40 s, for 1 s; was 0.6 at t = 7.40 s, reached it at t = 7.51 s"
    )


def test_never_above_with_abs_and_seen_within() -> None:
    a, b, c = _expect(
        "  - {signal: front_slip, abs: true, never_above: 0.15}\n"
        "  - {signal: front_slip, never_above: 0.15}\n"
        "  - {signal: velocity, below: 0.5, after: fault_start, seen_within_s: 2}\n"
    )
    oa, ob, oc = evaluate([a, b, c], _columns())
    assert not oa.passed and "|front_slip|" in oa.message and "0.2 at t = 7.00 s" in oa.message
    assert ob.passed  # -0.2 is not above 0.15
    # v < 0.5 first at 7.51 s, 2.51 s after the fault start: not within 2 s
    assert not oc.passed and "closest 1 at t = 7.00 s" in oc.message


def test_dtc_and_status() -> None:
    a, b = _expect(
        "  - {dtc: {spn: 1234, fmi: 5}, after: edc_a.open, seen_within_s: 1}\n"
        "  - {dtc: {spn: 1234, fmi: 4}, after: edc_a.open, seen_within_s: 1}\n"
    )
    oa, ob = evaluate([a, b], _columns())
    assert oa.passed and not ob.passed
    # no status expectation: a run that did not complete fails on that
    out = evaluate([a], _columns(), status="failed: engine stalled at t = 3.00 s")
    assert [o.passed for o in out] == [True, False]
    assert (
        out[1].message == "expected the run completed; it was failed: engine stalled at t = 3.00 s"
    )
    (s,) = _expect("  - {status: stalled}\n")
    assert evaluate([s], _columns(), status="failed: engine stalled at t = 3.00 s")[0].passed


def test_anchor_that_never_comes_fails_readably() -> None:
    (e,) = _expect("  - {signal: velocity, below: 9, after: d8.short}\n")
    (o,) = evaluate([e], _columns())
    assert not o.passed
    assert o.message == "velocity: the window's start never came: d8.short was never active"


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ("  - {signal: velocity, belw: 3}\n", "s.yaml:5: unknown key 'belw' in expect entry 1"),
        ("  - {signal: speed, below: 3}\n", "s.yaml:5: unknown signal 'speed'"),
        ("  - {signal: active_faults, below: 3}\n", "unknown signal 'active_faults'"),
        ("  - {signal: velocity, below: 3, above: 1}\n", "give exactly one condition"),
        ("  - {signal: velocity}\n", "give exactly one condition of: within, below"),
        ("  - {below: 3}\n", "s.yaml:5: expect entry 1: missing key 'signal'"),
        ("  - {signal: velocity, below: 3, after: edc_a.opn}\n", "unknown mode 'opn'"),
        ("  - {signal: velocity, never_above: 3, within_s: 1}\n", "no within_s/seen_within_s"),
        ("  - {signal: velocity, within: {of: 1}}\n", "missing key 'tol'"),
        ("  - {status: done}\n", "is not one of: completed, failed, stalled"),
        ("  - {signal: velocity, below: fast}\n", "'below' must be a number"),
    ],
)
def test_parse_errors_name_the_line_and_what_is_allowed(entry: str, message: str) -> None:
    with pytest.raises(ScenarioError) as exc:
        _expect(entry)
    assert message in str(exc.value)
    assert str(exc.value).startswith("s.yaml:5:")
