"""Figures in the style of the thesis' Figures 6.1-6.9: stacked panels sharing one axis.

Panels (top to bottom): speed lever (accelerator pedal or joystick) and brake pedal [%], gear
[-], engine speed [1/min], pump and motor displacement [%], line pressures [bar], vehicle speed
[km/h], front and rear wheel slip [-]; a second figure adds the work environment (loading force
[kN], payload [kg]) and the route (slope [%]). Drawn once over time [s] and once over path [m].
matplotlib's Agg back end: no display needed. Files: ``PLOTDIR/time.png``, ``PLOTDIR/path.png``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from mwm_plant.machine import RAD_S_TO_RPM


def _panels(c: Mapping[str, Sequence[Any]]) -> list[tuple[str, list[tuple[str, list[float]]]]]:
    pedal = [100.0 * v for v in c["op_accelerator_pedal"]]
    joy = [100.0 * v for v in c["op_joystick"]]
    lever = pedal if max(pedal, default=0.0) >= max(joy, default=0.0) else joy
    lever_name = "pedal" if lever is pedal else "joystick"
    return [
        (
            "lever, brake [%]",
            [(lever_name, lever), ("brake", [100.0 * v for v in c["op_brake_pedal"]])],
        ),
        ("gear [-]", [("gear", [float(g) for g in c["gear"]])]),
        (
            "engine [1/min]",
            [
                ("n_CE", [v * RAD_S_TO_RPM for v in c["engine_speed"]]),
                ("n_DE", [v * RAD_S_TO_RPM for v in c["engine_speed_demand"]]),
            ],
        ),
        (
            "displacement [%]",
            [
                ("pump", [100.0 * v for v in c["pump_displacement_ratio"]]),
                ("motor", [100.0 * v for v in c["motor_displacement_ratio"]]),
            ],
        ),
        (
            "pressure [bar]",
            [
                ("p_A", [v / 1e5 for v in c["pressure_a"]]),
                ("p_B", [v / 1e5 for v in c["pressure_b"]]),
            ],
        ),
        ("speed [km/h]", [("v", [3.6 * v for v in c["velocity"]])]),
        ("slip [-]", [("front", list(c["front_slip"])), ("rear", list(c["rear_slip"]))]),
    ]


def _work_panels(c: Mapping[str, Sequence[Any]]) -> list[tuple[str, list[tuple[str, list[float]]]]]:
    return [
        ("loading force [kN]", [("F_load", [v / 1e3 for v in c["loading_force"]])]),
        ("payload [kg]", [("payload", list(c["payload_mass"]))]),
        ("slope [%]", [("slope", [100.0 * math.tan(v) for v in c["slope"]])]),
        ("fuel [l]", [("fuel used", [1e3 * (v - c["fuel_used"][0]) for v in c["fuel_used"]])]),
    ]


def _fault_panels(
    c: Mapping[str, Sequence[Any]],
) -> list[tuple[str, list[tuple[str, list[float]]]]]:
    """One panel with a bar per fault (TARGET.MODE) that was active in the run: fault i is
    drawn at i + 0.8 while active, at i otherwise; no panel without faults."""
    texts = c.get("active_faults") or []
    keys: dict[str, None] = {}
    for text in dict.fromkeys(texts):
        for part in str(text).split(";"):
            if part:
                keys[part.partition("=")[0]] = None
    if not keys:
        return []
    lines = []
    for i, key in enumerate(keys):
        active = [
            i + (0.8 if any(p.partition("=")[0] == key for p in str(t).split(";")) else 0.0)
            for t in texts
        ]
        lines.append((key, active))
    return [("faults active", lines)]


def _figure(
    x: Sequence[float],
    xlabel: str,
    panels: list[tuple[str, list[tuple[str, list[float]]]]],
    title: str,
    path: Path,
) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(
        len(panels), 1, sharex=True, figsize=(8.0, 1.45 * len(panels) + 0.8), squeeze=False
    )
    for ax, (label, lines) in zip(axes[:, 0], panels, strict=True):
        for name, ys in lines:
            ax.plot(x, ys, linewidth=0.9, label=name)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(True, linewidth=0.3)
        ax.tick_params(labelsize=7)
        if len(lines) > 1:
            ax.legend(fontsize=6, loc="upper right", frameon=False, ncol=len(lines))
    axes[-1, 0].set_xlabel(xlabel, fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.98))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_run(columns: Mapping[str, Sequence[Any]], title: str, plot_dir: Path) -> list[Path]:
    """Write the figures of one run; returns the files written."""
    if not columns or not columns.get("t"):
        return []
    panels = _panels(columns) + _work_panels(columns) + _fault_panels(columns)
    return [
        _figure(columns["t"], "time [s]", panels, title, plot_dir / "time.png"),
        _figure(columns["route_s"], "path [m]", panels, title, plot_dir / "path.png"),
    ]


def plot_sweep(
    xs: Sequence[float],
    series: Mapping[str, Sequence[float]],
    xlabel: str,
    title: str,
    path: Path,
) -> Path:
    """One panel per metric over the swept parameter (mwm-sim sweep)."""
    panels = [(name, [(name, list(ys))]) for name, ys in series.items()]
    return _figure(xs, xlabel, panels, title, path)
