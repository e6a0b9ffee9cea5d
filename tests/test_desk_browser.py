"""The desk in a real browser: headless Chromium (Debian's chromium + chromium-driver, selenium)
on the desk of a live `mwm-graph --real-time --desk` run; everything the page loads comes from
the desk (nothing from the internet).

With the mouse only, as a person would: the live values change, the plots scroll; direction F
and the accelerator pedal at 90 % drive the machine forward (vehicle speed above 2 km/h, the
park brake released); R and the pedal reverse it (below -1 km/h); pedal released and N stop
it (|v| < 0.1 km/h, held by the hold brake: brake torque > 0); the switch locks the
differential (the plant reports it locked); the slope slider sets a slope the plant reports in
% (100 tan(theta) of the commanded angle). Closing the page is a lost commander: the desk stops
publishing and the controller's operator watchdog holds the machine (its `operator input
timeouts` counter becomes 1, the controls come back in N). No console error all along. It
saves a screenshot (MWM_DESK_SCREENSHOT=PATH: there; src/mwm_desk/doc/desk.png is one).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import socket
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from helpers.procs import ProcessGroup

pytestmark = [pytest.mark.ros_graph, pytest.mark.timeout(150)]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def wait_for(cond: Callable[[], Any], timeout: float, what: str) -> Any:
    deadline = time.monotonic() + timeout
    last: Any = None
    while time.monotonic() < deadline:
        try:
            last = cond()
        except Exception as exc:  # noqa: BLE001 - an element being replaced: try again
            last = exc
        if last and not isinstance(last, Exception):
            return last
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout:g} s waiting for {what} (last: {last!r})")


def browser() -> Any:
    pytest.importorskip("selenium")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    for exe in ("chromium", "chromedriver"):
        if shutil.which(exe) is None:
            pytest.fail(f"no {exe}: bash ros2_ws/setup.sh installs chromium chromium-driver")
    opts = webdriver.ChromeOptions()
    opts.binary_location = shutil.which("chromium") or ""
    for a in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
              "--window-size=1500,1500", "--disable-gpu"):  # fmt: skip
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    return webdriver.Chrome(options=opts, service=Service(shutil.which("chromedriver")))


def test_desk_drives_the_machine_with_the_mouse(procs: ProcessGroup, tmp_path: Path) -> None:
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    port = free_port()
    graph = procs.spawn(
        [sys.executable, "-m", "mwm_bringup.run", "--real-time", "--desk-port", str(port),
         "--duration", "120"],
        name="mwm-graph",
        cwd=tmp_path,  # the record button's recordings: tmp_path/out/desk/desk-*
        env={**procs.env, "MWM_GRAPH_VERBOSE": "1"},  # every node's output: the watchdog's
    )  # fmt: skip
    graph.wait_for_line("desk_node as", 60)
    drv = browser()
    url = f"http://127.0.0.1:{port}/"

    def css(sel: str) -> Any:
        return drv.find_element(By.CSS_SELECTOR, sel)

    def signal(key: str) -> str:
        return str(css(f'[data-signal="{key}"]').text)

    def number(key: str) -> float:
        return float(signal(key))

    def commander() -> str:
        return str(css('[data-role="commander"]').text)

    def until_taken(act: Callable[[], None], taken: Callable[[], bool], what: str) -> None:
        """Act (a click) until the desk shows it took it (a person looks and clicks again)."""
        for _ in range(3):
            act()
            try:
                wait_for(taken, 5, what)
                return
            except AssertionError:
                continue
        drv.save_screenshot(str(tmp_path / "not-taken.png"))
        raise AssertionError(
            f"the desk did not take {what}: {commander()!r} (page: {tmp_path}/not-taken.png)"
        )

    def click_at(control: str, frac: float) -> None:
        """A click on a slider's track at ``frac`` of its width."""
        el = css(f'[data-control="{control}"]')
        w = el.size["width"]
        ActionChains(drv).move_to_element_with_offset(el, (frac - 0.5) * w, 0).click().perform()

    def pedal(frac: float) -> None:
        def taken() -> bool:
            v = float(commander().split("pedal ")[1].split(",")[0])
            return abs(v - frac) < 0.05

        until_taken(lambda: click_at("accelerator_pedal", frac), taken, f"pedal {frac}")

    def press(control: str, text: str) -> None:
        def act() -> None:
            css(f'[data-control="{control}"]').find_element(
                By.XPATH, f".//button[.//span[normalize-space()='{text}']]"
            ).click()

        until_taken(act, lambda: commander().startswith(f"desk commands: {text},"), text)

    def state() -> str:
        keys = ("velocity", "engine_speed", "pump_displacement_ratio", "park_brake_applied")
        return (
            f"{ {k: signal(k) for k in keys} } {commander()!r} "
            f"{css('[data-role=health]').text!r} {css('[data-role=nodes]').text!r}"
        )

    def until(cond: Callable[[], Any], timeout: float, what: str) -> Any:
        try:
            return wait_for(cond, timeout, what)
        except AssertionError as exc:
            raise AssertionError(f"{exc}; desk: {state()}") from None

    def open_desk() -> None:
        drv.get(url)
        wait_for(lambda: signal("engine_speed") not in ("", "-"), 30, "a live engine speed")

    try:
        deadline = time.monotonic() + 30
        while True:  # the server is up once desk_node is ready
            try:
                open_desk()
                break
            except Exception:  # noqa: BLE001
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        # live values change and the plots scroll: machine time advances in both
        plot = '[data-plot="vehicle-speed"]'
        t1 = wait_for(lambda: float(css(plot).get_attribute("data-t1") or 0), 15, "a plot")
        wait_for(
            lambda: float(css(plot).get_attribute("data-t1") or 0) >= t1 + 1.0, 15, "plot scroll"
        )
        idle = number("engine_speed")
        assert 700 < idle < 1000, idle  # idle, engine at rest
        assert signal("park_brake_applied") in ("on", "off")

        # forward: F, accelerator pedal 90 %
        press("direction", "F")
        pedal(0.9)
        until(lambda: number("velocity") > 2.0, 20, "vehicle speed above 2 km/h forward")
        assert number("engine_speed") > idle + 300
        assert signal("park_brake_applied") == "off"

        # reverse: pedal off, R, pedal on
        pedal(0.0)
        press("direction", "R")
        pedal(0.9)
        until(lambda: number("velocity") < -1.0, 25, "vehicle speed below -1 km/h")

        # stop: pedal off, N: standing, held by the brakes
        pedal(0.0)
        press("direction", "N")
        until(lambda: abs(number("velocity")) < 0.1, 20, "the machine standing")
        wait_for(
            lambda: number("front_brake_torque") + number("park_brake_torque") > 0.0,
            10,
            "the machine held",
        )

        # the differential lock switch
        css('[data-control="diff_lock"]').click()
        wait_for(lambda: signal("diff_locked") == "on", 10, "the differential locked")

        # a slope: the slider at 80 % of [-cap, cap]; the plant reports 100 tan(theta) %
        click_at("slope", 0.8)
        label = css('[data-control="slope"]').find_element(By.XPATH, "./preceding::div[1]")
        theta = wait_for(
            lambda: float(label.text.split()[1]) if label.text.startswith("slope 0.") else 0,
            10,
            "a slope set",
        )
        assert theta > 0.05, label.text
        wait_for(
            lambda: abs(number("slope") - 100.0 * math.tan(theta)) < 0.15,
            10,
            f"the plant at the slope {theta} rad",
        )

        # a fault from the panel (the catalogue's first: engine_speed.stuck), then clear all
        css('[data-role="fault_inject"]').click()
        wait_for(lambda: signal("active_faults") == "engine_speed.stuck", 10, "the fault active")
        css('[data-role="fault_clear_all"]').click()
        wait_for(lambda: signal("active_faults") == "none", 10, "the fault cleared")

        # record and stop: a closed rosbag2 folder with the machine's states in it
        css('[data-role="record"]').click()
        wait_for(lambda: "recording to" in css('[data-role="record_state"]').text, 10, "rec")
        folder = Path(css('[data-role="record_state"]').text.split("recording to ")[1])
        log = tmp_path / f"{folder}.log"  # the desk's recorder_node's output
        wait_for(lambda: "first message on /machine_state" in log.read_text(), 20, "recording")
        t_rec = float(css(plot).get_attribute("data-t1") or 0)
        wait_for(  # a second of machine time in the recording
            lambda: float(css(plot).get_attribute("data-t1") or 0) >= t_rec + 1.0, 10, "1 s"
        )
        css('[data-role="record"]').click()
        wait_for(lambda: "(exit 0)" in css('[data-role="record_state"]').text, 20, "closed")
        counts = json.loads((tmp_path / folder / "record_counts.json").read_text())
        assert counts["/machine_state"] >= 50, counts  # 100 Hz for more than a second

        shot = Path(os.environ.get("MWM_DESK_SCREENSHOT", tmp_path / "desk.png"))
        drv.execute_script("window.scrollTo(0, 0)")
        drv.save_screenshot(str(shot))
        assert shot.stat().st_size > 10_000

        # the page goes away: a lost commander; the controller's watchdog holds the machine
        timeout_line = "no operator input for"

        def timeouts() -> int:
            return sum(timeout_line in line for line in graph.lines)

        before = timeouts()
        drv.get("about:blank")
        wait_for(lambda: timeouts() > before, 15, "the controller's operator_input timeout")
        open_desk()
        seen: list[str] = []

        def health_count(what: str) -> int:
            seen.append(css('[data-role="health"]').text)
            return int(seen[-1].split(what)[1].split(",")[0].split(";")[0])

        try:
            wait_for(lambda: health_count("operator input timeouts ") >= 1, 15, "the health")
        except AssertionError:
            raise AssertionError(f"no operator_input timeout in {seen[-1:]}") from None
        assert int(seen[-1].split(" commander losses")[0].split()[-1]) >= 1
        # the controls came back held: N
        active = css('[data-control="direction"]').find_element(
            By.CSS_SELECTOR, "button[aria-pressed='true']"
        )
        assert active.text.strip() == "N"

        errors = [e for e in drv.get_log("browser") if e.get("level") == "SEVERE"]
        assert errors == [], errors
        # everything the page loaded came from the desk itself: nothing from the internet
        requests = {
            json.loads(e["message"])["message"]["params"]["request"]["url"]
            for e in drv.get_log("performance")
            if '"Network.requestWillBeSent"' in e["message"]
        }
        foreign = [u for u in requests if not u.startswith((url, "about:", "data:", "blob:"))]
        assert len(requests) > 10 and foreign == [], foreign
    finally:
        drv.quit()
    assert graph.running(), graph.output
    assert graph.stop(timeout=15) in (0, 130, 3), graph.output
