"""Figures of working cycles for reports, in the style of the thesis' Figures 6.1-6.9.

* :func:`plot_run`: one run as stacked panels sharing one axis, drawn over time
  (``time.*``) and over path (``path.*``): speed lever and brake, gear, engine speed, pump and
  motor displacement, line pressures, vehicle speed, wheel slip, loading force, payload, slope,
  fuel, and the faults active (when any were). A signal constant over the whole run gets no
  panel: it is named with its value in one text line under the panels. Vertical lines mark the
  segments of the scenario; the caption lists them as sentences (:func:`segment_sentence`).
* :func:`plot_overlay`: two or more runs of one scenario (normal against optimal) in the same
  panels, over time and over path.
* :func:`plot_thesis`: our fuel and cycle time per cycle and mode against the thesis' Tables
  6.1 and 6.2 (:mod:`.thesis`), and optimal against normal in %.

Every figure is written as a PNG at :data:`PNG_DPI` dpi and as a PDF (vector). Every symbol is
explained in words in the legend or the axis label, from the one table :data:`SIGNALS`
(symbol, time series column, unit, explanation). matplotlib's Agg back end: no display needed.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mwm_plant.machine import RAD_S_TO_RPM

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .scenario import Scenario, Segment

PNG_DPI = 200
"""Resolution of the PNG files [dots per inch]."""
FORMATS = ("png", "pdf")
"""The files of each figure: a raster image and a vector one."""

WIDTH_IN = 11.0  # figure width [in]: 2200 px at 200 dpi
PANEL_IN = 1.2  # height of one panel [in]
LEFT, RIGHT = 0.075, 0.70  # axes area (fractions of the width); the legends right of it
FONT = 9  # axis labels and legends [pt]
CAPTION_CHARS = 170  # caption line length


@dataclass(frozen=True)
class Signal:
    """One plotted quantity: the only place its symbol, unit and meaning are written."""

    symbol: str  # the thesis' symbol where it has one (matplotlib mathtext)
    column: str  # time series column (mwm-sim run / mwm-analyze), SI
    unit: str  # unit shown
    words: str  # what it is, in words
    scale: float = 1.0  # shown = scale * column
    kind: str = ""  # "" scaled; "since_start": minus the first value; "grade": 100 tan

    @property
    def plain(self) -> str:
        """The symbol without mathtext markup: ``n_CE``, ``η``."""
        text = self.symbol.replace("$", "").replace("\\mathrm", "")
        for name, letter in _GREEK.items():
            text = text.replace("\\" + name, letter)
        return text.replace("{", "").replace("}", "")

    @property
    def label(self) -> str:
        """Legend text: symbol and explanation."""
        return f"{self.symbol}  {self.words}"

    def values(self, c: Mapping[str, Sequence[Any]]) -> list[float] | None:
        """The shown values of a run, None when the run has no such column."""
        if self.kind == "high":
            if "pressure_a" not in c or "pressure_b" not in c:
                return None
            return [
                self.scale * max(_f(a), _f(b))
                for a, b in zip(c["pressure_a"], c["pressure_b"], strict=True)
            ]
        if self.column not in c:
            return None
        raw = [_f(v) for v in c[self.column]]
        if self.kind == "since_start":
            first = next((v for v in raw if math.isfinite(v)), 0.0)
            return [self.scale * (v - first) for v in raw]
        if self.kind == "grade":
            return [self.scale * math.tan(v) for v in raw]
        return [self.scale * v for v in raw]


_GREEK = {"varepsilon": "ε", "eta": "η", "gamma": "γ", "theta": "θ"}


def _f(v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


_SIGNALS = (
    Signal(r"$\varepsilon_\mathrm{CE}$", "op_accelerator_pedal", "%",
           "accelerator pedal (lever, normal mode)", 100.0),
    Signal(r"$\eta$", "op_joystick", "%", "joystick (lever, optimal mode)", 100.0),
    Signal(r"$\gamma$", "op_brake_pedal", "%", "brake pedal", 100.0),
    Signal(r"$G_\mathrm{GB}$", "gear", "-", "gear engaged (0 while shifting)"),
    Signal(r"$n_\mathrm{CE}$", "engine_speed", "1/min", "engine speed, actual", RAD_S_TO_RPM),
    Signal(r"$n_\mathrm{DE}$", "engine_speed_demand", "1/min",
           "engine speed demanded (lever)", RAD_S_TO_RPM),
    Signal(r"$e_\mathrm{HG}$", "pump_displacement_ratio", "%",
           "pump displacement (< 0: reverse)", 100.0),
    Signal(r"$e_\mathrm{HM}$", "motor_displacement_ratio", "%", "motor displacement", 100.0),
    Signal(r"$p_\mathrm{A}$", "pressure_a", "bar", "pressure of HST line A", 1e-5),
    Signal(r"$p_\mathrm{B}$", "pressure_b", "bar", "pressure of HST line B", 1e-5),
    Signal(r"$p_\mathrm{H}$", "pressure_high", "bar",
           "high-pressure line (the higher of A and B)", 1e-5, "high"),
    Signal(r"$v_\mathrm{CoG}$", "velocity", "km/h", "vehicle speed (< 0: reverse)", 3.6),
    Signal(r"$s_\mathrm{LF}$", "front_slip", "%", "front wheel slip", 100.0),
    Signal(r"$s_\mathrm{LR}$", "rear_slip", "%", "rear wheel slip", 100.0),
    Signal(r"$F_\mathrm{Load}$", "loading_force", "kN", "loading force against travel", 1e-3),
    Signal(r"$m_\mathrm{L}$", "payload_mass", "kg", "payload"),
    Signal(r"$\theta$", "slope", "%", "slope, forward direction", 100.0, "grade"),
    Signal(r"$V_\mathrm{f}$", "fuel_used", "l", "fuel used since the start", 1e3, "since_start"),
)  # fmt: skip
SIGNALS: dict[str, Signal] = {s.column: s for s in _SIGNALS}
"""Every plotted signal by its time series column."""


@dataclass(frozen=True)
class Panel:
    """One axis of a figure: a quantity and the signals drawn on it (all in the same unit)."""

    quantity: str
    columns: tuple[str, ...]

    @property
    def unit(self) -> str:
        return SIGNALS[self.columns[0]].unit

    @property
    def ylabel(self) -> str:
        return f"{self.quantity}\n[{self.unit}]"


RUN_PANELS = (
    Panel("lever, brake", ("op_accelerator_pedal", "op_joystick", "op_brake_pedal")),
    Panel("gear", ("gear",)),
    Panel("engine speed", ("engine_speed", "engine_speed_demand")),
    Panel("displacement", ("pump_displacement_ratio", "motor_displacement_ratio")),
    Panel("line pressure", ("pressure_a", "pressure_b")),
    Panel("vehicle speed", ("velocity",)),
    Panel("wheel slip", ("front_slip", "rear_slip")),
    Panel("loading force", ("loading_force",)),
    Panel("payload", ("payload_mass",)),
    Panel("slope", ("slope",)),
    Panel("fuel", ("fuel_used",)),
)
"""The panels of :func:`plot_run`, top to bottom."""

OVERLAY_PANELS = (
    Panel("speed lever", ("op_accelerator_pedal", "op_joystick")),
    Panel("engine speed", ("engine_speed",)),
    Panel("pump displacement", ("pump_displacement_ratio",)),
    Panel("motor displacement", ("motor_displacement_ratio",)),
    Panel("high pressure", ("pressure_high",)),
    Panel("vehicle speed", ("velocity",)),
    Panel("fuel", ("fuel_used",)),
)
"""The panels of :func:`plot_overlay`: one line per run in each (the lever: the one used)."""

X_AXES = {"t": "time [s]", "route_s": "path along the route [m]"}


def markdown_signals() -> str:
    """The README table of the plotted signals (generated: ``ros2_ws/gen_docs.py``)."""
    rows = ["| symbol | meaning | unit | time series column |", "|---|---|---|---|"]
    for sig in _SIGNALS:
        column = "`pressure_a`, `pressure_b`" if sig.kind == "high" else f"`{sig.column}`"
        how = {"since_start": " (since the start)", "grade": " (100 tan)"}.get(sig.kind, "")
        rows.append(f"| {sig.plain} | {sig.words} | {sig.unit} | {column}{how} |")
    return "\n".join(rows) + "\n"


# ------------------------------------------------------------------------------ the panels


@dataclass
class _Line:
    label: str
    ys: list[float]
    style: Mapping[str, Any]
    xs: list[float] | None = None  # its own x (overlays), else the figure's


@dataclass
class _Axis:
    ylabel: str
    lines: list[_Line]
    yticks: bool = True  # False: the lines are bars (faults), no scale


def _constant(ys: Sequence[float]) -> float | None:
    """The value of a signal that never changes (NaN samples ignored), else None."""
    vals = [v for v in ys if math.isfinite(v)]
    if not vals:
        return math.nan
    lo, hi = min(vals), max(vals)
    return lo if hi - lo <= 1e-9 * max(1.0, abs(hi)) else None


def _value_text(sig: Signal, value: float) -> str:
    unit = "" if sig.unit == "-" else f" {sig.unit}"
    return f"{sig.words}: {sig.symbol} = {value + 0.0:.4g}{unit}"


def run_axes(
    c: Mapping[str, Sequence[Any]], panels: Sequence[Panel] = RUN_PANELS
) -> tuple[list[_Axis], list[str], list[str]]:
    """The axes of a run's figure, the texts of its constant signals and the signals the run
    did not record (all NaN: a recording without operator input): a panel whose signals are
    all constant is left out; a constant signal beside varying ones is left out of its panel;
    each is named with its value."""
    axes: list[_Axis] = []
    constants: list[str] = []
    missing: list[str] = []
    for panel in panels:
        varying: list[_Line] = []
        const: list[str] = []
        for col in panel.columns:
            sig = SIGNALS[col]
            ys = sig.values(c)
            if ys is None:
                continue
            value = _constant(ys)
            if value is None:
                varying.append(_Line(sig.label, ys, {}))
            elif not math.isfinite(value):
                missing.append(f"{sig.words} {sig.symbol}")
            else:
                const.append(_value_text(sig, value))
        constants += const
        if varying:
            axes.append(_Axis(panel.ylabel, varying))
    axes += _fault_axes(c)
    return axes, constants, missing


def _fault_axes(c: Mapping[str, Sequence[Any]]) -> list[_Axis]:
    """One panel with a bar per fault (TARGET.MODE) that was active in the run: fault i is
    drawn at i + 0.8 while active, at i otherwise; no panel without faults."""
    texts = c.get("active_faults") or []
    keys: dict[str, None] = {}
    for text in dict.fromkeys(texts):
        for part in str(text).split(";"):
            if part and part != "nan":
                keys[part.partition("=")[0]] = None
    if not keys:
        return []
    lines = []
    for i, key in enumerate(keys):
        active = [
            i + (0.8 if any(p.partition("=")[0] == key for p in str(t).split(";")) else 0.0)
            for t in texts
        ]
        lines.append(_Line(f"{key} (raised: active)", active, {}))
    return [_Axis("faults\nactive", lines, yticks=False)]


# ---------------------------------------------------------------------------- the segments


def _number(x: float, unit: str) -> str:
    return f"{x:g} {unit}"


def segment_sentence(seg: Segment, number: int, drive_mode: str = "normal") -> str:
    """A segment as a sentence: ``2. Reverse with the load: 15 m in reverse at 2000 1/min in
    first gear, then stop at the mark.`` (``gear: auto`` reads as the operator model drives it
    in ``drive_mode``)."""
    name = seg.name[:1].upper() + seg.name[1:]
    where = {1: "forward", -1: "in reverse", 0: "in neutral"}[seg.direction]
    extent = (
        _number(seg.length_m, "m")
        if seg.length_m is not None
        else _number(seg.duration_s or 0, "s")
    )
    parts = [f"{extent} {where}"]
    if seg.slope_pct:
        parts.append(f"on a {seg.slope_pct:+g} % slope")
    if seg.engine_speed_rpm is not None:
        parts.append(f"at {seg.engine_speed_rpm:g} 1/min")
    elif seg.lever is not None:
        parts.append(f"with the lever at {100 * seg.lever:g} %")
    if seg.direction != 0:
        auto = (
            f"with the operator's shift (up {seg.shift_at_s:g} s after starting off)"
            if drive_mode == "normal"
            else "with the controller's automatic shift"
        )
        parts.append({"1": "in first gear", "2": "in second gear"}.get(seg.gear, auto))
    if seg.brake:
        parts.append(f"with the brake at {100 * seg.brake:g} %")
    text = f"{number}. {name}: " + " ".join(parts)
    if seg.stop:
        text += ", then stop" + (" at the mark" if seg.length_m is not None else "")
        if seg.dwell_s:
            text += f" and stand {seg.dwell_s:g} s"
    return text + "."


def segment_starts(c: Mapping[str, Sequence[Any]], x: str) -> list[tuple[int, float]]:
    """(segment index, x where it starts) from the ``segment`` column (0-based); [] without."""
    seg = c.get("segment")
    if not seg or x not in c:
        return []
    out: list[tuple[int, float]] = []
    prev = None
    for k, xv in zip(seg, c[x], strict=True):
        k = int(_f(k)) if math.isfinite(_f(k)) else -1
        if k != prev and k >= 0:
            out.append((k, _f(xv)))
        prev = k
    return out


def driver_segments(scenario: Scenario, c: Mapping[str, Sequence[Any]]) -> dict[str, list[Any]]:
    """The scenario driver's ``segment`` and ``route_s`` columns for recorded machine states
    (a recording of the live graph has no such columns): the same driver code stepped on the
    recorded states gives the segments the live driver was in (exact for a lockstep run)."""
    from .operator import ScenarioDriver

    drv = ScenarioDriver(scenario)
    keys = ("engine_speed", "velocity", "distance", "gear", "engine_stalled")
    seg: list[Any] = []
    route: list[Any] = []
    for i, t in enumerate(c["t"]):
        step = drv.step(float(t), {k: c[k][i] for k in keys})
        seg.append(step.segment)
        route.append(step.route_s)
    return {"segment": seg, "route_s": route}


# ------------------------------------------------------------------------------- drawing


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _caption(paragraphs: Sequence[str]) -> list[str]:
    lines: list[str] = []
    for p in paragraphs:
        lines += textwrap.wrap(p, CAPTION_CHARS, subsequent_indent="    ") or [""]
    return lines


def _stacked(
    x: Sequence[float],
    xlabel: str,
    axes_spec: Sequence[_Axis],
    title: str,
    subtitle: str,
    caption: Sequence[str],
    marks: Sequence[tuple[str, float]] = (),
    legend_top: Sequence[_Line] = (),
    side_legends: bool = True,
) -> Figure:
    """Stacked panels sharing x; legends right of each panel; title, subtitle; caption lines
    under the panels; ``marks`` (label, x): vertical lines with their label above the top."""
    plt = _plt()
    lines = _caption(caption)
    n = max(len(axes_spec), 1)
    side_legends = side_legends and not legend_top
    top_in = (0.95 if subtitle else 0.7) + (0.3 if legend_top else 0.0)
    bottom_in = 0.6 + 0.16 * len(lines)
    panel_in = PANEL_IN * (1.0 if side_legends else 1.25)  # no legends beside: wider, taller
    height = n * panel_in + top_in + bottom_in
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(WIDTH_IN, height), squeeze=False)
    fig.subplots_adjust(
        left=LEFT,
        right=RIGHT if side_legends else 0.975,
        top=1 - top_in / height,
        bottom=bottom_in / height,
        hspace=0.18,
    )
    for ax, spec in zip(axes[:, 0], axes_spec, strict=False):
        for line in spec.lines:
            xs = x if line.xs is None else line.xs
            ax.plot(xs, line.ys, linewidth=1.0, label=line.label, **line.style)
        ax.set_ylabel(spec.ylabel, fontsize=FONT)
        if not spec.yticks:
            ax.set_yticks([])
        ax.grid(True, linewidth=0.3)
        ax.tick_params(labelsize=FONT - 1)
        if side_legends:
            ax.legend(
                fontsize=FONT - 0.5,
                loc="upper left",
                bbox_to_anchor=(1.01, 1.0),
                frameon=False,
                borderaxespad=0.0,
                handlelength=1.6,
            )
        for _label, xm in marks:
            ax.axvline(xm, color="0.55", linewidth=0.6, linestyle=":")
    top = axes[0, 0]
    for label, xm in marks:
        top.annotate(
            label,
            (xm, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(2, 2),
            textcoords="offset points",
            fontsize=FONT - 1,
            color="0.3",
        )
    axes[-1, 0].set_xlabel(xlabel, fontsize=FONT)
    fig.suptitle(title, fontsize=FONT + 3, x=LEFT, ha="left", y=1 - 0.18 / height)
    fig.text(LEFT, 1 - 0.5 / height, subtitle, fontsize=FONT, ha="left", va="center", color="0.25")
    if legend_top:
        fig.legend(
            handles=[axes[0, 0].get_lines()[i] for i in range(len(legend_top))],
            labels=[line.label for line in legend_top],
            loc="upper left",
            bbox_to_anchor=(LEFT, 1 - 0.68 / height),
            ncol=len(legend_top),
            fontsize=FONT,
            frameon=False,
            borderaxespad=0.0,
        )
    y = (bottom_in - 0.5) / height
    for text in lines:
        fig.text(LEFT, y, text, fontsize=FONT - 1, ha="left", va="top", color="0.15")
        y -= 0.16 / height
    return fig


def save(fig: Figure, base: Path) -> list[Path]:
    """``base``.png (:data:`PNG_DPI`) and ``base``.pdf; closes the figure."""
    plt = _plt()
    base.parent.mkdir(parents=True, exist_ok=True)
    out = []
    for fmt in FORMATS:
        path = base.with_suffix("." + fmt)
        meta = {"Software": None} if fmt == "png" else {"Creator": None, "Producer": None}
        fig.savefig(path, dpi=PNG_DPI, metadata=meta)
        out.append(path)
    plt.close(fig)
    return out


def run_title(scenario_title: str, drive_mode: str, when: datetime | None = None) -> str:
    """``Mode B load-and-carry (Table 6.2), normal drive mode, 2026-12-21 16:40 UTC`` (the
    date: ``when``, default now; no drive mode part when ``drive_mode`` is '')."""
    stamp = (when or datetime.now(UTC)).astimezone(UTC).strftime("%Y-%m-%d %H:%M UTC")
    mode = f"{drive_mode} drive mode, " if drive_mode else ""
    return f"{scenario_title}, {mode}{stamp}"


def run_figure(
    c: Mapping[str, Sequence[Any]],
    x: str,
    title: str,
    subtitle: str = "",
    scenario: Scenario | None = None,
) -> Figure:
    """The figure of one run over ``x`` (``t`` or ``route_s``)."""
    axes, constants, missing = run_axes(c)
    starts = segment_starts(c, x)
    segs = scenario.segments if scenario is not None else ()
    marks = [(str(k + 1), xv) for k, xv in starts if k < len(segs) or not segs]
    caption = []
    if constants:
        caption.append("Constant over the run: " + "; ".join(constants) + ".")
    if missing:
        caption.append("Not in the recording: " + "; ".join(missing) + ".")
    if scenario is not None and segs:
        caption.append("Segments (dotted lines, numbered at the top):")
        caption += ["  " + segment_sentence(s, s.index + 1, scenario.drive_mode) for s in segs]
    return _stacked([_f(v) for v in c[x]], X_AXES[x], axes, title, subtitle, caption, marks)


def plot_run(
    columns: Mapping[str, Sequence[Any]],
    title: str,
    plot_dir: Path,
    subtitle: str = "",
    scenario: Scenario | None = None,
) -> list[Path]:
    """Write the figures of one run (``time.png/pdf``, ``path.png/pdf``); the files."""
    if not columns or not columns.get("t"):
        return []
    files: list[Path] = []
    for x, name in (("t", "time"), ("route_s", "path")):
        if x in columns:
            fig = run_figure(columns, x, title, subtitle, scenario)
            files += save(fig, plot_dir / name)
    return files


# ------------------------------------------------------------------------------- overlay


@dataclass(frozen=True)
class Run:
    """One run for an overlay or the thesis chart: its time series and summary."""

    columns: Mapping[str, Sequence[Any]]
    summary: Mapping[str, Any]
    when: datetime | None = None  # when it ran (for the title)

    @property
    def drive_mode(self) -> str:
        return str(self.summary.get("drive_mode", "?"))

    @property
    def label(self) -> str:
        s = self.summary
        fuel, time = s.get("fuel_l"), s.get("cycle_time_s")
        figures = f": fuel {fuel:.4f} l, cycle {time:.1f} s" if fuel is not None else ""
        status = s.get("status", "completed")
        return f"{self.drive_mode} drive mode{figures}" + (
            f" ({status})" if status != "completed" else ""
        )


MODE_COLOURS = {"normal": "tab:blue", "optimal": "tab:orange"}


def overlay_figure(runs: Sequence[Run], x: str, title: str, subtitle: str = "") -> Figure:
    """The runs in the same panels (:data:`OVERLAY_PANELS`), one colour per run."""
    axes: list[_Axis] = []
    symbols: list[str] = []
    for panel in OVERLAY_PANELS:
        lines = []
        used: list[Signal] = []
        for i, run in enumerate(runs):
            style = {"color": MODE_COLOURS.get(run.drive_mode, f"C{i + 2}")}
            best: tuple[Signal, list[float]] | None = None
            for col in panel.columns:
                sig = SIGNALS[col]
                ys = sig.values(run.columns)
                if ys is not None and (best is None or _constant(ys) is None):
                    best = (sig, ys)
            if best is not None:
                xs = [_f(v) for v in run.columns[x]]
                lines.append(_Line(run.label, best[1], style, xs))
                if best[0] not in used:
                    used.append(best[0])
        if lines:
            syms = ", ".join(s.symbol for s in used)
            axes.append(_Axis(f"{panel.quantity}\n{syms} [{panel.unit}]", lines))
            symbols += [f"{s.symbol} {s.words}" for s in used]
    caption = ["Symbols: " + "; ".join(symbols) + "."]
    return _stacked([], X_AXES[x], axes, title, subtitle, caption, legend_top=axes[0].lines)


def plot_overlay(runs: Sequence[Run], title: str, base: Path, subtitle: str = "") -> list[Path]:
    """``base``-time.png/pdf and ``base``-path.png/pdf: the runs overlaid."""
    files: list[Path] = []
    for x, name in (("t", "time"), ("route_s", "path")):
        if all(x in r.columns for r in runs):
            fig = overlay_figure(runs, x, title, subtitle)
            files += save(fig, base.with_name(f"{base.name}-{name}"))
    return files


# ----------------------------------------------------------------------- against the thesis


def thesis_entry(
    scenario: Scenario, normal: Mapping[str, Any], optimal: Mapping[str, Any]
) -> dict[str, Any]:
    """One row of the comparison (``mwm-sim compare``'s compare.json): the scenario, its
    thesis row (Table 6.1/6.2) and both runs' summaries."""
    from .thesis import lookup

    ref = lookup(scenario.thesis)
    entry: dict[str, Any] = {
        "scenario": scenario.name,
        "label": ref.label if ref else scenario.name,
        "table": ref.table if ref else None,
        "normal": dict(normal),
        "optimal": dict(optimal),
    }
    if ref is not None:
        entry["thesis_normal"] = {"fuel_l": ref.normal.fuel_l, "time_s": ref.normal.time_s}
        entry["thesis_optimal"] = {"fuel_l": ref.optimal.fuel_l, "time_s": ref.optimal.time_s}
    return entry


def _category(entry: Mapping[str, Any]) -> str:
    from .thesis import TABLE_6_1_TITLE, TABLE_6_2_TITLE

    mode = {"6.1": TABLE_6_1_TITLE, "6.2": TABLE_6_2_TITLE}[str(entry["table"])].rsplit("- ", 1)
    return f"{mode[-1]}, {entry['label']} 1/min" if entry["table"] == "6.1" else mode[-1]


def thesis_figure(entries: Sequence[Mapping[str, Any]], title: str, subtitle: str = "") -> Figure:
    """Grouped bars per cycle (the rows with thesis numbers): fuel [l], cycle time [s] for
    both modes, ours and the thesis'; optimal against normal [%], ours and the thesis'."""
    from .thesis import relative

    plt = _plt()
    rows = [e for e in entries if e.get("table")]
    names = [_category(e) for e in rows]
    if len(rows) <= 2:  # one or two cycles: the three panels side by side
        fig, grid = plt.subplots(1, 3, figsize=(WIDTH_IN, 4.8), squeeze=False)
        fig.subplots_adjust(left=LEFT, right=0.98, top=0.72, bottom=0.16, wspace=0.35)
        axes = grid.T
    else:
        fig, axes = plt.subplots(3, 1, figsize=(WIDTH_IN, 9.6), squeeze=False)
        fig.subplots_adjust(left=LEFT, right=0.98, top=0.875, bottom=0.1, hspace=0.45)
    width = 0.2
    xs = list(range(len(rows)))

    def bars(
        ax: Any, series: Sequence[tuple[str, list[float], Mapping[str, Any]]], fmt: str
    ) -> None:
        k = len(series)
        for j, (label, vals, style) in enumerate(series):
            pos = [x + (j - (k - 1) / 2) * width for x in xs]
            b = ax.bar(pos, vals, width * 0.92, label=label, **style)
            ax.bar_label(b, [format(v, fmt) for v in vals], fontsize=FONT - 2, padding=1.5)
        ax.set_xticks(xs, names, fontsize=FONT)
        ax.tick_params(axis="y", labelsize=FONT - 1)
        ax.grid(True, axis="y", linewidth=0.3)
        ax.margins(y=0.18)

    ours = MODE_COLOURS
    light = {"normal": "#a6c8e8", "optimal": "#ffc896"}

    def mode_series(key: str, thesis_key: str) -> list[tuple[str, list[float], Mapping[str, Any]]]:
        out: list[tuple[str, list[float], Mapping[str, Any]]] = []
        for mode in ("normal", "optimal"):
            out.append((f"ours, {mode}", [_f(e[mode][key]) for e in rows], {"color": ours[mode]}))
            out.append(
                (
                    f"thesis, {mode}",
                    [_f(e[f"thesis_{mode}"][thesis_key]) for e in rows],
                    {"color": light[mode], "hatch": "///", "edgecolor": ours[mode]},
                )
            )
        return out

    bars(axes[0, 0], mode_series("fuel_l", "fuel_l"), ".4f")
    axes[0, 0].set_ylabel("fuel used [l]", fontsize=FONT)
    bars(axes[1, 0], mode_series("cycle_time_s", "time_s"), ".1f")
    axes[1, 0].set_ylabel("cycle time [s]", fontsize=FONT)

    def rel(e: Mapping[str, Any], key: str, tkey: str, thesis: bool) -> float:
        if thesis:
            return relative(_f(e["thesis_optimal"][tkey]), _f(e["thesis_normal"][tkey]))
        return relative(_f(e["optimal"][key]), _f(e["normal"][key]))

    rel_series = [
        ("fuel, ours", [rel(e, "fuel_l", "fuel_l", False) for e in rows], {"color": "tab:green"}),
        (
            "fuel, thesis",
            [rel(e, "fuel_l", "fuel_l", True) for e in rows],
            {"color": "#b5e0b5", "hatch": "///", "edgecolor": "tab:green"},
        ),
        ("time, ours", [rel(e, "cycle_time_s", "time_s", False) for e in rows],
         {"color": "tab:purple"}),
        (
            "time, thesis",
            [rel(e, "cycle_time_s", "time_s", True) for e in rows],
            {"color": "#dcc6ec", "hatch": "///", "edgecolor": "tab:purple"},
        ),
    ]  # fmt: skip
    bars(axes[2, 0], rel_series, "+.1f")
    axes[2, 0].axhline(0.0, color="0.3", linewidth=0.6)
    axes[2, 0].set_ylabel("optimal vs normal [%]", fontsize=FONT)
    side = len(rows) <= 2
    for i in (0, 2):  # the fuel and time panels share their legend
        axes[i, 0].legend(fontsize=FONT - 1, ncol=2 if side else 4, loc="lower left",
                          frameon=False, bbox_to_anchor=(0.0, 1.02), borderaxespad=0.0)  # fmt: skip
    failed = [
        f"{_category(e)} {m} ({e[m].get('status')})"
        for e in rows
        for m in ("normal", "optimal")
        if not e[m].get("completed", True)
    ]
    h = fig.get_figheight()
    fig.suptitle(title, fontsize=FONT + 3, x=LEFT, ha="left", y=1 - 0.2 / h)
    fig.text(LEFT, 1 - 0.5 / h, subtitle, fontsize=FONT, ha="left", va="center", color="0.25")
    tables = {
        "6.1": "Table 6.1 (Mode A, per demanded engine speed)",
        "6.2": "Table 6.2 (Mode B)",
    }
    shown = [tables[t] for t in tables if any(str(e["table"]) == t for e in rows)]
    note = (
        "Optimal vs normal = 100 (optimal - normal) / normal, as the tables' last block. "
        f"Thesis: {' and '.join(shown)}."
        + (" Runs that did not complete: " + ", ".join(failed) + "." if failed else "")
    )
    for i, line in enumerate(_caption([note])):
        fig.text(LEFT, (0.35 - i * 0.16) / h, line, fontsize=FONT - 1, ha="left", va="top")
    return fig


def plot_thesis(
    entries: Sequence[Mapping[str, Any]], base: Path, title: str = "", subtitle: str = ""
) -> list[Path]:
    """``base``.png/pdf: :func:`thesis_figure`; [] when no entry has thesis numbers."""
    if not any(e.get("table") for e in entries):
        return []
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    title = title or f"Our figures against the thesis' Tables 6.1 and 6.2, {stamp}"
    return save(thesis_figure(entries, title, subtitle), base)


# --------------------------------------------------------------------------------- sweeps


def plot_sweep(
    xs: Sequence[float],
    series: Mapping[str, Sequence[float]],
    xlabel: str,
    title: str,
    path: Path,
) -> Path:
    """One panel per metric over the swept parameter (mwm-sim sweep); ``path`` is the PNG,
    the PDF is written beside it."""
    style = {"marker": "o", "markersize": 3}
    axes = [_Axis(name, [_Line(name, [_f(v) for v in ys], style)]) for name, ys in series.items()]
    fig = _stacked([_f(v) for v in xs], xlabel, axes, title, "", [], side_legends=False)
    save(fig, path.with_suffix(""))
    return path.with_suffix(".png")
