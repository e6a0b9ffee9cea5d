"""mwm-test: one line per test, exit codes, JUnit XML valid for CI servers, the report.

The deliberately wrong expectation (data/wrong_expectation.yaml: "velocity never above 0.1 m/s"
on a drive that reaches 1 m/s) must fail with a readable message and exit 1, offline and through
the live lockstep graph alike (the same message: the lockstep run is the offline run); the
shipped fault suite must pass offline with the built-in controller.
"""

from __future__ import annotations

import re
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from mwm_bringup.testbench import (
    EXIT_FAIL,
    EXIT_OK,
    EXIT_USAGE,
    dtc_codes,
    health_of,
    main,
    signal_unit,
)

HERE = Path(__file__).resolve().parent
WRONG = HERE / "data" / "wrong_expectation.yaml"
XSD = HERE / "junit.xsd"
FAILURE = re.compile(
    r"crawls \(wrong on purpose\): velocity: expected never above 0\.1 from the start "
    r"\(t = 0\.00 s\) to the end; was (0\.1\d*) at t = (\d\.\d\d) s"
)


def _validate(xml: Path) -> None:
    from lxml import etree

    schema = etree.XMLSchema(etree.parse(str(XSD)))
    doc = etree.parse(str(xml))
    assert schema.validate(doc), schema.error_log


def test_the_schema_refuses_what_ci_servers_refuse(tmp_path: Path) -> None:
    from lxml import etree

    schema = etree.XMLSchema(etree.parse(str(XSD)))
    bad = [
        '<testsuites><testsuite name="s" failures="0" errors="0"/></testsuites>',  # no tests
        '<testsuites><testsuite name="s" tests="1" failures="0" errors="0">'
        '<testcase classname="c"/></testsuite></testsuites>',  # testcase without name
        '<testsuites><testsuite name="s" tests="1" failures="0" errors="0" time="1,5 s">'
        "</testsuite></testsuites>",  # not a time
        '<testsuites><testsuite name="s" tests="1" failures="0" errors="0">'
        '<testcase name="x"><verdict/></testcase></testsuite></testsuites>',  # unknown element
    ]
    for text in bad:
        assert not schema.validate(etree.fromstring(text)), text


def test_a_wrong_expectation_fails_readably_exit_1_junit_and_report(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    junit, report = tmp_path / "out" / "junit.xml", tmp_path / "report"
    code = main([str(WRONG), "--offline", "--junit", str(junit), "--report", str(report)])
    out = capsys.readouterr().out
    assert code == EXIT_FAIL
    line = next(ln for ln in out.splitlines() if ln.startswith("FAIL "))
    assert line.split()[1] == "wrong_expectation"
    m = FAILURE.search(line)
    assert m, line
    # the first sample above 0.1 m/s: it was above 0.1 and the machine starts off within 1 s
    assert float(m.group(1)) > 0.1 and float(m.group(2)) < 1.0
    assert "mwm-test: 0 passed, 1 failed, 0 errors, 0 skipped" in out
    _validate(junit)
    root = ET.parse(junit).getroot()
    suite = root.find("testsuite")
    assert suite is not None and suite.get("tests") == "1" and suite.get("failures") == "1"
    (case,) = suite.findall("testcase")
    failure = case.find("failure")
    assert failure is not None and FAILURE.search(failure.get("message", ""))
    # the two right expectations passed: one failure only, each expectation one output line
    assert len([ln for ln in (failure.text or "").splitlines() if ln]) == 1
    system_out = (case.findtext("system-out") or "").splitlines()
    assert [ln.split()[0] for ln in system_out] == ["FAIL", "PASS", "PASS"]
    md = (report / "report.md").read_text()
    assert "| wrong_expectation | FAIL |" in md
    png = report / "wrong_expectation_1.png"
    assert f"]({png.name})" in md and png.stat().st_size > 5000


def test_the_shipped_fault_suite_passes_offline(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("mwm_cycles.cycles.scenario_faults")  # the faults: list of scenarios
    junit = tmp_path / "faults.xml"
    code = main(["--offline", "--junit", str(junit)])
    out = capsys.readouterr().out
    assert code == EXIT_OK, out
    results = [ln.split()[0] for ln in out.splitlines() if ln[:5].strip() in ("PASS", "SKIP")]
    assert results.count("SKIP") == 3  # the can_* tests need the bus
    assert results.count("PASS") >= 25
    _validate(junit)
    skipped = ET.parse(junit).getroot().findall(".//skipped")
    assert len(skipped) == 3 and all("needs the bus" in s.get("message", "") for s in skipped)


def test_user_errors_are_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    suite = tmp_path / "s.yaml"
    suite.write_text("name: s\ntests: [nope.yaml]\n")
    assert main([str(suite), "--offline"]) == EXIT_USAGE
    assert capsys.readouterr().err.strip() == f"mwm-test: {suite}:2: no scenario file nope.yaml"
    suite.write_text("name: s\ntest: [a.yaml]\n")
    assert main([str(suite), "--offline"]) == EXIT_USAGE
    err = capsys.readouterr().err.strip()
    assert "no scenario" in err or "unknown key" in err
    bad = tmp_path / "b.yaml"
    bad.write_text(WRONG.read_text().replace("never_above: 0.1", "never_abov: 0.1"))
    assert main([str(bad), "--offline"]) == EXIT_USAGE
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"mwm-test: {bad}:10: unknown key 'never_abov' in expect entry 1")
    assert main([str(WRONG), "--offline", "--controller", "can"]) == EXIT_USAGE
    assert capsys.readouterr().err.strip() == (
        "mwm-test: --offline runs the built-in controller: use it with --controller node"
    )
    assert main([str(WRONG), "--controller", "ecu"]) == EXIT_USAGE
    assert capsys.readouterr().err.strip() == (
        "mwm-test: argument --controller: invalid choice: 'ecu' (choose from 'node', 'loop', 'can')"
    )


def test_dtc_text_and_units() -> None:
    # the bridge's DTC monitor text (CA:SPN.FMI) as the dtc column's SPN:FMI codes
    assert dtc_codes("engine:190.0;transmission:520192.5") == "190:0;520192:5"
    assert dtc_codes("") == ""
    assert (signal_unit("velocity"), signal_unit("cmd_pump_current_a")) == ("m/s", "A")


def test_health_verdict_of_a_summary() -> None:
    assert health_of({}) == ("ok", [])
    assert health_of({"health": "ok"}) == ("ok", [])
    assert health_of({"health": {"verdict": "degraded", "reasons": ["12 states late"]}}) == (
        "degraded",
        ["12 states late"],
    )


def test_live_lockstep_gives_the_offline_verdict(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A small subset through mwm-graph (the built-in controller node, lockstep), judged on
    the recordings: the wrong expectation fails the same way, at the same time and value, as
    offline; with the scenario faults in place, a sensor fault's safe state passes live too."""
    tests = [str(WRONG)]
    try:
        import mwm_cycles.cycles.scenario_faults  # noqa: F401
        from mwm_cycles.cycles.scenario import shipped_dir

        tests.append(str(shipped_dir() / "faults" / "sensor_engine_speed_not_available.yaml"))
    except ImportError:
        pass
    out = tmp_path / "runs"
    proc = subprocess.run(
        ["mwm-test", *tests, "--out", str(out), "--junit", str(tmp_path / "j.xml")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == EXIT_FAIL, proc.stdout + proc.stderr
    live = FAILURE.search(proc.stdout)
    assert live, proc.stdout + proc.stderr
    assert main([str(WRONG), "--offline"]) == EXIT_FAIL
    offline = FAILURE.search(capsys.readouterr().out)
    assert offline and live.groups() == offline.groups()
    bag = out / "wrong_expectation" / "wrong_expectation" / "recording"
    assert bag.is_dir()
    _replay_matches_the_recording(bag, tmp_path)
    if len(tests) > 1:
        assert re.search(r"^PASS +sensor_engine_speed_not_available ", proc.stdout, re.M)
    _validate(tmp_path / "j.xml")


def _replay_matches_the_recording(bag: Path, tmp_path: Path) -> None:
    """The live run's recording replayed offline (replay: {recording: BAG}) drives the machine
    through the very states it recorded: the answers to each state are played back."""
    from mwm_bringup.analysis import load_columns
    from mwm_cycles.cycles.runner import run_scenario
    from mwm_cycles.cycles.scenario import loads_scenario

    rec, _ = load_columns(bag)
    sc = loads_scenario(f"name: again\nreplay: {{recording: {bag}}}\n", str(tmp_path / "r.yaml"))
    again = run_scenario(sc)
    assert again.completed, again.status
    n = len(rec["t"]) - 1
    assert n > 300  # the 3 s drive and the stop
    for key in ("velocity", "engine_speed", "distance"):
        assert again.columns[key][:n] == pytest.approx(rec[key][:n], abs=1e-9), key
