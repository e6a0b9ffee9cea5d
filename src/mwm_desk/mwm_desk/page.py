"""The desk's web page, built with NiceGUI (no ROS import).

:func:`build` registers the page ``/`` for a :class:`Backend` (the node gives it the telemetry,
the commander and the actions that need ROS). Each open page updates itself ``plot_rate_hz``
times per second over NiceGUI's websocket (no reload), sends a heartbeat every 0.1 s (the
commander's, :mod:`.commander`) and shows:

- the run's health (real-time factor, overruns, watchdog and command timeouts, the verdict),
  who commands the machine, and every node's diagnostics level;
- the operator's controls and the environment, each with ``data-control="<field>"``;
- the fault panel (plant_node's ``inject_fault`` service) and the record button;
- the live values, each with ``data-signal="<key>"`` (:mod:`.catalogue`), and the scrolling
  plots (``data-plot="<slug>"``, ``data-t0`` / ``data-t1``: the machine time they span);
- the current run against a reference run (velocity over distance).
"""

from __future__ import annotations

import json
import math
import re
import time
from collections.abc import Awaitable, Callable
from typing import Any, Protocol

from mwm_common.faults import CATALOGUE

from .catalogue import BY_KEY, PLOTS, VALUES, plot_unit
from .commander import Commander, Outcome
from .reference import Reference
from .telemetry import LEVELS, Telemetry

COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e")
LEVEL_COLOURS = {0: "positive", 1: "warning", 2: "negative", 3: "grey"}
BEAT_MS = 100  # the page's heartbeat period
DIRECTIONS = {1: "F", 0: "N", -1: "R"}


# appends new samples to the page's uPlot charts (NiceGUI's getElement: the Vue component,
# .chart its uPlot) and keeps the last `window` seconds; a reset (time back) starts afresh;
# data-t0 / data-t1 on the plot tell the machine time it spans (browser tests)
APPEND_JS = """
window.mwmDeskAppend = (updates, window) => {
  for (const [id, cols] of Object.entries(updates)) {
    const el = getElement(id);
    const chart = el && el.chart;
    if (!chart || !cols[0].length) continue;
    const old = chart.data;
    const last = old[0].length ? old[0][old[0].length - 1] : -Infinity;
    let data = cols[0][0] > last ? old.map((s, i) => Array.from(s).concat(cols[i])) : cols;
    const t1 = data[0][data[0].length - 1];
    let k = 0;
    while (k < data[0].length - 1 && data[0][k] < t1 - window - 1e-6) k++;
    data = data.map((s) => s.slice(k));
    chart.setData(data);
    el.$el.dataset.t0 = data[0][0].toFixed(2);
    el.$el.dataset.t1 = t1.toFixed(2);
  }
};
"""


def slug(title: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-")


class Backend(Protocol):
    telemetry: Telemetry
    commander: Commander
    rate_hz: float
    reference: Reference | None

    def inject_fault(self, faults: str, clear: bool, duration: float) -> str: ...
    def recording(self) -> str: ...
    def toggle_recording(self) -> str: ...
    def load_reference(self, folder: str) -> str: ...


def fault_choices() -> dict[str, str]:
    """``TARGET.MODE`` -> its text in the fault panel's list (from the fault catalogue)."""
    out = {}
    for t in CATALOGUE:
        for m in t.modes:
            value = f" (VALUE {m.default:g} {m.unit})".rstrip() if m.takes_value else ""
            out[f"{t.name}.{m.name}"] = f"{t.name}.{m.name}{value}"
    return out


def build(backend: Backend, run_io: Callable[..., Awaitable[Any]] | None = None) -> None:
    """Register the page (call before the server starts). ``run_io(f, *args)`` runs a blocking
    call off the event loop (nicegui.run.io_bound)."""
    from nicegui import run, ui

    io = run_io or run.io_bound
    tele = backend.telemetry
    cmd = backend.commander
    lim = cmd.limits

    @ui.page("/", title="mwm-hil desk")
    def index() -> None:  # noqa: C901 - one page, built top to bottom
        ui.add_head_html(f"<script>{APPEND_JS}</script>")
        ui.query("body").classes("bg-grey-2")
        notes = ui.label("").classes("text-caption text-orange-9").props('data-role="notes"')

        def show(out: Outcome) -> None:
            if out.note:
                notes.set_text(out.note)

        # ---------------------------------------------------------------- health
        with ui.row().classes("items-center").style("width:100%; gap:0.5rem"):
            ui.label("mwm-hil desk").classes("text-h6")
            commander_badge = ui.badge("held").props('data-role="commander"')
            verdict_badge = ui.badge("health -").props('data-role="verdict"')
            health_line = ui.label("").classes("text-caption").props('data-role="health"')
        node_row = ui.row().style("width:100%; gap:0.25rem").props('data-role="nodes"')
        node_chips: dict[str, Any] = {}

        controls: dict[str, Any] = {}
        with ui.row().classes("no-wrap items-start").style("width:100%; gap:0.5rem"):
            # ------------------------------------------------------------ controls
            with ui.column().style("width:20rem; gap:0.25rem"):
                with ui.card().style("width:100%"):
                    ui.label("Operator").classes("text-subtitle2")

                    def op(name: str) -> Callable[[Any], None]:
                        return lambda e: show(cmd.set_operator(name, e.value))

                    o = cmd.operator
                    controls["drive_mode"] = ui.toggle(
                        {0: "normal", 1: "optimal"}, value=o.drive_mode, on_change=op("drive_mode")
                    ).props('data-control="drive_mode" dense')
                    controls["direction"] = ui.toggle(
                        DIRECTIONS, value=o.direction, on_change=op("direction")
                    ).props('data-control="direction" dense')
                    for name, text in (
                        ("accelerator_pedal", "accelerator pedal"),
                        ("joystick", "joystick"),
                        ("brake_pedal", "brake pedal"),
                    ):
                        lo, hi = (-1.0, 1.0) if name == "joystick" else (0.0, 1.0)
                        ui.label(text).classes("text-caption")
                        controls[name] = ui.slider(
                            min=lo, max=hi, step=0.01, value=getattr(o, name), on_change=op(name)
                        ).props(f'data-control="{name}" label')
                    with ui.row().style("gap:0.25rem"):
                        for name, text in (("gear_down", "gear -"), ("gear_up", "gear +")):
                            ui.button(text, on_click=lambda _e, n=name: show(cmd.pulse(n))).props(
                                f'data-control="{name}" dense'
                            )
                    with ui.row().style("gap:0.25rem"):
                        controls["diff_lock"] = ui.switch(
                            "diff lock", value=o.diff_lock, on_change=op("diff_lock")
                        ).props('data-control="diff_lock"')
                        controls["work_mode"] = ui.switch(
                            "work mode", value=o.work_mode, on_change=op("work_mode")
                        ).props('data-control="work_mode"')

                with ui.card().style("width:100%"):
                    ui.label("Environment").classes("text-subtitle2")
                    env = cmd.environment_now

                    def en(name: str) -> Callable[[Any], None]:
                        def apply(e: Any) -> None:
                            out = cmd.set_environment(name, e.value)
                            show(out)
                            if out.accepted and out.applied != e.value:
                                sync_environment()

                        return apply

                    lo, hi = lim.ranges["slope"]
                    slope_label = ui.label("slope").classes("text-caption")
                    controls["slope"] = ui.slider(
                        min=lo, max=hi, step=0.005, value=env.slope, on_change=en("slope")
                    ).props('data-control="slope"')
                    controls["surface"] = (
                        ui.select(
                            list(lim.surfaces),
                            value=env.surface,
                            label="surface",
                            on_change=en("surface"),
                        )
                        .props('data-control="surface" dense')
                        .style("width:100%")
                    )
                    lo, hi = lim.ranges["rolling_resistance"]
                    controls["rolling_resistance"] = (
                        ui.number(
                            "rolling resistance (< 0: the surface's)",
                            value=env.rolling_resistance,
                            min=lo,
                            max=hi,
                            step=0.005,
                            on_change=en("rolling_resistance"),
                        )
                        .props('data-control="rolling_resistance" dense')
                        .style("width:100%")
                    )
                    lo, hi = lim.ranges["loading_force"]
                    ui.label("loading force [N]").classes("text-caption")
                    controls["loading_force"] = ui.slider(
                        min=lo,
                        max=hi,
                        step=500.0,
                        value=env.loading_force,
                        on_change=en("loading_force"),
                    ).props('data-control="loading_force" label')
                    lo, hi = lim.ranges["payload_mass"]
                    ui.label("payload [kg]").classes("text-caption")
                    controls["payload_mass"] = ui.slider(
                        min=lo,
                        max=hi,
                        step=50.0,
                        value=env.payload_mass,
                        on_change=en("payload_mass"),
                    ).props('data-control="payload_mass" label')

                    def sync_environment() -> None:
                        e = cmd.environment_now
                        for n in (
                            "slope",
                            "surface",
                            "rolling_resistance",
                            "loading_force",
                            "payload_mass",
                        ):
                            if controls[n].value != getattr(e, n):
                                controls[n].set_value(getattr(e, n))

                with ui.card().style("width:100%"):
                    ui.label("Faults").classes("text-subtitle2")
                    choices = fault_choices()
                    fault = (
                        ui.select(choices, value=next(iter(choices)), label="fault")
                        .props('data-role="fault" dense')
                        .style("width:100%")
                    )
                    with ui.row().classes("no-wrap").style("gap:0.25rem"):
                        fvalue = ui.input("VALUE", value="").props('data-role="fault_value" dense')
                        fdur = ui.number("for [s] (0: until cleared)", value=0.0, min=0.0).props(
                            'data-role="fault_duration" dense'
                        )
                    fault_result = ui.label("").classes("text-caption")

                    async def fault_call(clear: bool, every: bool = False) -> None:
                        text = "" if every else str(fault.value)
                        if fvalue.value.strip() and not clear:
                            text += f"={fvalue.value.strip()}"
                        msg = await io(backend.inject_fault, text, clear, float(fdur.value or 0))
                        fault_result.set_text(msg)

                    with ui.row().style("gap:0.25rem"):
                        ui.button("inject", on_click=lambda: fault_call(False)).props(
                            'data-role="fault_inject" dense color=negative'
                        )
                        ui.button("clear", on_click=lambda: fault_call(True)).props(
                            'data-role="fault_clear" dense'
                        )
                        ui.button("clear all", on_click=lambda: fault_call(True, True)).props(
                            'data-role="fault_clear_all" dense flat'
                        )

                with ui.card().style("width:100%"):
                    ui.label("Recording").classes("text-subtitle2")
                    rec_label = (
                        ui.label(backend.recording() or "not recording")
                        .classes("text-caption")
                        .props('data-role="record_state"')
                    )

                    async def toggle() -> None:
                        rec_label.set_text(await io(backend.toggle_recording))
                        rec_button.set_text("stop" if backend.recording() else "record")

                    rec_button = ui.button(
                        "stop" if backend.recording() else "record", on_click=toggle
                    ).props('data-role="record" dense')

            # ------------------------------------------------------------ values, plots
            with ui.column().style("flex: 1 1 0; min-width: 0; gap: 0.5rem"):
                value_labels: dict[str, Any] = {}
                with ui.card().style("width:100%"):
                    with ui.grid(columns=8).style("width:100%; column-gap:0.75rem; row-gap:0"):
                        for s in VALUES:
                            with ui.column().style("gap:0"):
                                unit = f" [{s.unit}]" if s.unit else ""
                                ui.label(f"{s.field}{unit}").classes("text-caption text-grey-7")
                                value_labels[s.key] = (
                                    ui.label("-")
                                    .props(f'data-signal="{s.key}"')
                                    .classes("text-body2 text-weight-medium")
                                )
                plots: dict[str, Any] = {}
                with ui.grid(columns=3).style("width:100%; gap:0.5rem"):
                    for title, sigs in PLOTS.items():
                        with ui.card().style("padding:0.25rem"):
                            opts = {
                                "title": f"{title} [{plot_unit(sigs)}]",
                                "scales": {"x": {"time": False}},
                                "legend": {"show": True, "live": False},
                                "cursor": {"show": False},
                                "axes": [{}, {"size": 52}],
                                "series": [
                                    {"label": "t [s]"},
                                    *(
                                        {"label": s.field, "stroke": COLOURS[i], "width": 1.5}
                                        for i, s in enumerate(sigs)
                                    ),
                                ],
                            }
                            plots[title] = (
                                ui.uplot(opts, tele.plot_data(title))
                                .style("width:100%; height:14rem")
                                .props(f'data-plot="{slug(title)}"')
                            )
                with ui.card().style("width:100%; padding:0.25rem"):
                    with ui.row().classes("items-center").style("gap:0.5rem"):
                        ui.label("Current run against a reference run").classes("text-subtitle2")
                        ref_path = (
                            ui.input("reference: a result folder")
                            .props('data-role="reference" dense')
                            .style("width:24rem")
                        )
                        ref_note = ui.label(
                            backend.reference.label if backend.reference else "no reference"
                        ).classes("text-caption")

                        async def load_ref() -> None:
                            ref_note.set_text(await io(backend.load_reference, ref_path.value))

                        ui.button("load", on_click=load_ref).props("dense")
                    ref_opts = {
                        "title": "velocity [km/h] over distance [m]",
                        "scales": {"x": {"time": False}},
                        "cursor": {"show": False},
                        "legend": {"show": True, "live": False},
                        "axes": [{}, {"size": 52}],
                        "series": [
                            {"label": "distance [m]"},
                            {"label": "this run", "stroke": COLOURS[0], "spanGaps": True},
                            {"label": "reference", "stroke": COLOURS[1], "spanGaps": True},
                        ],
                    }
                    ref_plot = (
                        ui.uplot(ref_opts, [[], [], []])
                        .style("width:100%; height:14rem")
                        .props('data-plot="reference"')
                    )

        # ---------------------------------------------------------------- updates
        state = {"generation": cmd.generation, "last_health": 0.0, "ref": None, "hist_n": -1}
        sent: dict[str, float] = {}  # per plot: the machine time of the last sample sent

        def sync_operator() -> None:
            o = cmd.operator
            for n in (
                "drive_mode",
                "direction",
                "accelerator_pedal",
                "joystick",
                "brake_pedal",
                "diff_lock",
                "work_mode",
            ):
                if controls[n].value != getattr(o, n):
                    controls[n].set_value(getattr(o, n))

        def tick() -> None:
            if cmd.generation != state["generation"]:
                state["generation"] = cmd.generation
                sync_operator()
            values = tele.values()
            for key, lab in value_labels.items():
                text = BY_KEY[key].text(values[key])
                if lab.text != text:
                    lab.set_text(text)
            slope = cmd.environment_now.slope
            text = f"slope {slope:.3f} rad ({100 * math.tan(slope):.1f} %)"
            if slope_label.text != text:
                slope_label.set_text(text)
            # only the new samples go to the page; it appends them and drops what left the
            # window (a whole window per plot at 10 Hz is megabytes a second: a loaded machine
            # then cannot keep the websocket alive)
            updates = {}
            for title, plot in plots.items():
                cols = tele.plot_since(title, sent.get(title))
                if cols[0]:
                    sent[title] = cols[0][-1]
                    updates[str(plot.id)] = cols
            if updates:
                ui.run_javascript(f"mwmDeskAppend({json.dumps(updates)}, {tele.window_s})")
            commanding = cmd.commanding()
            o = cmd.operator
            badge = (
                f"desk commands: {DIRECTIONS[o.direction]}, pedal {o.accelerator_pedal:.2f}, "
                f"joystick {o.joystick:.2f}, brake {o.brake_pedal:.2f}"
                if commanding
                else "held: no page commands"
            )
            if commander_badge.text != badge:
                commander_badge.set_text(badge)
            colour = "positive" if commanding else "grey"
            if commander_badge.props.get("color") != colour:
                commander_badge.props(f"color={colour}")
            now = time.monotonic()
            if now - state["last_health"] >= 1.0:
                state["last_health"] = now
                update_health(now)
                update_reference()

        def update_health(now: float) -> None:
            v = tele.health_figures()
            c = v.get("criteria", {})

            def fig(key: str) -> str:
                x = c.get(key, {}).get("value") if isinstance(c.get(key), dict) else None
                return "-" if x is None else f"{x:g}"

            health_line.set_text(
                f"real-time factor {fig('real_time_factor')}, overruns {fig('overruns')}, "
                f"watchdog timeouts {fig('watchdog_timeouts')}, operator input timeouts "
                f"{fig('controller_input_timeouts')}, command timeouts "
                f"{fig('bridge_command_timeouts')}, messages lost {fig('messages_lost')}; "
                f"desk: {cmd.saturated} saturated, {cmd.rejected} rejected, "
                f"{cmd.losses} commander losses"
            )
            verdict = str(v.get("verdict", "-"))
            verdict_badge.set_text(f"health {verdict}")
            verdict_badge.props(f"color={'positive' if verdict == 'ok' else 'negative'}")
            for st in tele.node_levels(now):
                chip = node_chips.get(st.name)
                text = f"{st.name}: {LEVELS.get(st.level, st.level)}"
                if chip is None:
                    with node_row:
                        chip = ui.badge(text).props(f'data-node="{st.name}"')
                    node_chips[st.name] = chip
                chip.set_text(text)
                chip.props(f"color={LEVEL_COLOURS.get(st.level, 'grey')}")

        def update_reference() -> None:
            h = tele.history()
            ref = backend.reference
            if len(h["t"]) == state["hist_n"] and ref is state["ref"]:
                return
            state["hist_n"], state["ref"] = len(h["t"]), ref
            xs = [*h["distance"], *(ref.distance if ref else [])]
            order = sorted(range(len(xs)), key=xs.__getitem__)
            n = len(h["distance"])
            cur = [*(3.6 * v for v in h["velocity"]), *([None] * (len(xs) - n))]
            rv = [*([None] * n), *(3.6 * v for v in (ref.velocity if ref else []))]
            ref_plot.data = [
                [xs[i] for i in order],
                [cur[i] for i in order],
                [rv[i] for i in order],
            ]
            ref_plot.update()

        ui.timer(1.0 / backend.rate_hz, tick)
        ui.on("desk_beat", lambda _e: cmd.beat())
        ui.run_javascript(f'setInterval(() => emitEvent("desk_beat"), {BEAT_MS})')
