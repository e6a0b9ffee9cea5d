"""JUnit XML of a test run, as Jenkins (junit / xUnit plugin), GitLab and GitHub read it.

Plain Python (xml.etree), no ROS import. One ``<testsuites>`` with one ``<testsuite>`` per
suite, one ``<testcase>`` per scenario; a failed expectation is a ``<failure>``, a run that
could not be judged (a node crashed, no recording) an ``<error>``, a test that the backend cannot
run a ``<skipped>``. ``test/junit.xsd`` (the attributes and elements that the Jenkins xUnit
plugin's junit-10.xsd allows for these elements) validates it in the tests.
"""

from __future__ import annotations

import socket
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

PASS, FAIL, ERROR, SKIP = "PASS", "FAIL", "ERROR", "SKIP"


@dataclass
class CaseResult:
    name: str
    result: str  # PASS | FAIL | ERROR | SKIP
    duration_s: float
    messages: list[str] = field(default_factory=list)  # failures / the error / the skip reason
    output: list[str] = field(default_factory=list)  # one line per expectation
    classname: str = ""
    file: str = ""


def _time(s: float) -> str:
    return f"{max(s, 0.0):.3f}"


def _clean(text: str) -> str:
    """XML 1.0 allows no control characters but tab, newline, carriage return."""
    return "".join(ch for ch in text if ch in "\t\n\r" or ord(ch) >= 0x20)


def junit_xml(
    suite: str,
    cases: Sequence[CaseResult],
    *,
    timestamp: str,
    properties: dict[str, str] | None = None,
) -> str:
    total = sum(c.duration_s for c in cases)
    root = ET.Element(
        "testsuites",
        name=suite,
        tests=str(len(cases)),
        failures=str(sum(c.result == FAIL for c in cases)),
        errors=str(sum(c.result == ERROR for c in cases)),
        time=_time(total),
    )
    ts = ET.SubElement(
        root,
        "testsuite",
        name=suite,
        tests=str(len(cases)),
        failures=str(sum(c.result == FAIL for c in cases)),
        errors=str(sum(c.result == ERROR for c in cases)),
        skipped=str(sum(c.result == SKIP for c in cases)),
        time=_time(total),
        timestamp=timestamp,
        hostname=socket.gethostname(),
    )
    if properties:
        props = ET.SubElement(ts, "properties")
        for k, v in properties.items():
            ET.SubElement(props, "property", name=k, value=_clean(v))
    for c in cases:
        tc = ET.SubElement(
            ts, "testcase", name=c.name, classname=c.classname or suite, time=_time(c.duration_s)
        )
        first = _clean(c.messages[0]) if c.messages else ""
        body = _clean("\n".join(c.messages))
        if c.result == FAIL:
            ET.SubElement(tc, "failure", message=first, type="expectation").text = body
        elif c.result == ERROR:
            ET.SubElement(tc, "error", message=first, type="run").text = body
        elif c.result == SKIP:
            ET.SubElement(tc, "skipped", message=first)
        if c.output:
            ET.SubElement(tc, "system-out").text = _clean("\n".join(c.output))
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_junit(path: str | Path, suite: str, cases: Sequence[CaseResult], **kw: object) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(junit_xml(suite, cases, **kw), encoding="utf-8")  # type: ignore[arg-type]
    return p
