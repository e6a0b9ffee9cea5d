"""The figures of a run, an overlay and the thesis chart, asserted on the matplotlib figure
objects and the files: titles with scenario, mode and date; no panel for a constant signal
(named in the caption instead); every symbol explained in words; 200 dpi PNG and a PDF;
the overlay carries both modes; the thesis bars are Tables 6.1/6.2's numbers."""

from __future__ import annotations

import json
import math
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import matplotlib
import pandas as pd
import pytest
from PIL import Image

from mwm_cycles.cycles import plots
from mwm_cycles.cycles.plotcli import main as plot_main
from mwm_cycles.cycles.scenario import load_scenario

matplotlib.use("Agg")
WHEN = datetime(2026, 12, 21, 16, 40, tzinfo=UTC)
RPM = 30.0 / math.pi


def columns(n: int = 300, mode: str = "normal", scale: float = 1.0) -> dict[str, list[Any]]:
    """A made-up run: everything varies except gear (1), slope (0), payload (0) and the lever
    the mode does not use (0); segment 0 for the first half, 1 after."""
    t = [0.01 * k for k in range(n)]
    ramp = [min(1.0, k / (n / 3)) for k in range(n)]
    lever = "op_accelerator_pedal" if mode == "normal" else "op_joystick"
    other = "op_joystick" if mode == "normal" else "op_accelerator_pedal"
    return {
        "t": t,
        lever: ramp,
        other: [0.0] * n,
        "op_brake_pedal": [1.0 if k > 0.9 * n else 0.0 for k in range(n)],
        "gear": [1] * n,
        "engine_speed": [(900 + 1100 * r) / RPM for r in ramp],
        "engine_speed_demand": [(850 + 1150 * r) / RPM for r in ramp],
        "pump_displacement_ratio": ramp,
        "motor_displacement_ratio": [1.0 - 0.3 * r for r in ramp],
        "pressure_a": [2e6 + 1e7 * r for r in ramp],
        "pressure_b": [2e6] * (n // 2) + [2.1e6] * (n - n // 2),
        "velocity": [scale * 1.4 * r for r in ramp],
        "front_slip": [0.01 * r for r in ramp],
        "rear_slip": [0.012 * r for r in ramp],
        "loading_force": [2000.0 if k > n / 2 else 0.0 for k in range(n)],
        "payload_mass": [0.0] * n,
        "slope": [0.0] * n,
        "fuel_used": [1e-7 * k * scale for k in range(n)],
        "distance": [0.01 * k * scale for k in range(n)],
        "route_s": [0.01 * k * scale for k in range(n)],
        "segment": [0] * (n // 2) + [1] * (n - n // 2),
    }


def texts(fig: Any) -> str:
    """The figure's own texts (title, subtitle, caption lines) as one line."""
    return " ".join(" ".join(t.get_text() for t in fig.texts).split())


def legend_texts(fig: Any) -> list[str]:
    out = []
    for ax in fig.axes:
        if ax.get_legend():
            out += [t.get_text() for t in ax.get_legend().get_texts()]
    for leg in fig.legends:
        out += [t.get_text() for t in leg.get_texts()]
    return out


def test_run_figure_title_constants_and_words() -> None:
    sc = load_scenario("mode_b")
    title = plots.run_title(sc.title, "normal", WHEN)
    assert title == "Mode B load-and-carry (Table 6.2), normal drive mode, 2026-12-21 16:40 UTC"
    fig = plots.run_figure(columns(), "t", title, "offline run", sc)
    assert fig._suptitle.get_text() == title
    labels = [ax.get_ylabel() for ax in fig.axes]
    # 11 panels; gear, payload and slope are constant: 8 left
    assert [label.replace("\n", " ") for label in labels] == [
        "lever, brake [%]",
        "engine speed [1/min]",
        "displacement [%]",
        "line pressure [bar]",
        "vehicle speed [km/h]",
        "wheel slip [%]",
        "loading force [kN]",
        "fuel [l]",
    ]
    for ax in fig.axes:
        for line in ax.get_lines():
            ys = [y for y in line.get_ydata() if math.isfinite(y)]
            if line.get_linestyle() != ":":  # the segment marks
                assert max(ys) > min(ys), (ax.get_ylabel(), line.get_label())
    caption = texts(fig)
    assert r"Constant over the run: joystick (lever, optimal mode): $\eta$ = 0 %;" in caption
    assert r"gear engaged (0 while shifting): $G_\mathrm{GB}$ = 1;" in caption
    assert r"payload: $m_\mathrm{L}$ = 0 kg; slope, forward direction: $\theta$ = 0 %." in caption
    assert "1. Forward to the heap, load: 15 m forward at 2000 1/min in first gear, then " \
        "stop at the mark and stand 3 s." in caption  # fmt: skip
    legends = legend_texts(fig)
    assert r"$n_\mathrm{CE}$  engine speed, actual" in legends
    assert r"$n_\mathrm{DE}$  engine speed demanded (lever)" in legends
    assert all(len(t.split("  ", 1)[-1]) > 5 for t in legends)  # a symbol has its words
    # the segment mark: segment 2 starts at t = 1.5 s
    top = fig.axes[0]
    assert [a.get_text() for a in top.texts] == ["1", "2"]
    assert [a.xy[0] for a in top.texts] == [0.0, 1.5]


def test_one_table_of_signals() -> None:
    for panel in (*plots.RUN_PANELS, *plots.OVERLAY_PANELS):
        assert len({plots.SIGNALS[c].unit for c in panel.columns}) == 1, panel
    table = plots.markdown_signals()
    assert "| n_CE | engine speed, actual | 1/min | `engine_speed` |" in table
    assert table.count("\n") == len(plots.SIGNALS) + 2


def test_files_are_200_dpi_png_and_pdf(tmp_path: Path) -> None:
    files = plots.save(plots.run_figure(columns(), "t", "title"), tmp_path / "time")
    assert [f.name for f in files] == ["time.png", "time.pdf"]
    with Image.open(tmp_path / "time.png") as im:
        assert im.info["dpi"] == pytest.approx((200, 200), abs=0.01)
        assert im.size[0] == round(plots.WIDTH_IN * 200)
    assert (tmp_path / "time.pdf").read_bytes()[:5] == b"%PDF-"


def test_overlay_has_both_modes() -> None:
    normal = plots.Run(columns(300), {"drive_mode": "normal", "fuel_l": 0.07, "cycle_time_s": 64.5})
    optimal = plots.Run(
        columns(250, "optimal"), {"drive_mode": "optimal", "fuel_l": 0.064, "cycle_time_s": 58.9}
    )
    fig = plots.overlay_figure([normal, optimal], "t", "Mode B: normal against optimal")
    assert legend_texts(fig) == [
        "normal drive mode: fuel 0.0700 l, cycle 64.5 s",
        "optimal drive mode: fuel 0.0640 l, cycle 58.9 s",
    ]
    for ax in fig.axes:
        lines = ax.get_lines()
        assert [len(line.get_xdata()) for line in lines] == [300, 250], ax.get_ylabel()
        assert [line.get_color() for line in lines] == ["tab:blue", "tab:orange"]
    # the lever the mode used: the pedal in normal, the joystick in optimal
    assert fig.axes[0].get_ylabel() == "speed lever\n" r"$\varepsilon_\mathrm{CE}$, $\eta$ [%]"
    assert max(fig.axes[0].get_lines()[1].get_ydata()) == pytest.approx(100.0)
    assert r"$n_\mathrm{CE}$ engine speed, actual" in texts(fig)


def test_thesis_chart_bars_are_the_tables_numbers() -> None:
    sc = load_scenario("mode_b")
    entry = plots.thesis_entry(
        sc, {"fuel_l": 0.07, "cycle_time_s": 64.0}, {"fuel_l": 0.063, "cycle_time_s": 60.8}
    )
    fig = plots.thesis_figure([entry], "t")
    fuel, time, rel = fig.axes
    heights = [[round(p.get_height(), 4) for p in c] for c in fuel.containers]
    assert heights == [[0.07], [0.0356], [0.063], [0.0276]]  # Table 6.2
    assert [[p.get_height() for p in c] for c in time.containers] == [
        [64.0],
        [70.0],
        [60.8],
        [62.0],
    ]
    # optimal vs normal: ours -10 % fuel, -5 % time; the thesis' -22.5 %, -11.4 %
    got = [round(c[0].get_height(), 1) for c in rel.containers]
    assert got == [-10.0, -22.5, -5.0, -11.4]
    assert [t.get_text() for t in fuel.get_xticklabels()] == ["Mode B"]
    caption = " ".join(t.get_text() for t in fig.texts)
    assert "Thesis: Table 6.2 (Mode B)." in caption and "6.1" not in caption  # only what it shows


def test_segment_sentences() -> None:
    sc = load_scenario("mode_a")
    assert plots.segment_sentence(sc.segments[1], 2) == (
        "2. Uphill 8 %: 150 m forward on a +8 % slope at 2000 1/min with the operator's shift "
        "(up 4 s after starting off)."
    )
    assert plots.segment_sentence(sc.segments[1], 2, "optimal").endswith(
        "at 2000 1/min with the controller's automatic shift."
    )
    kd = load_scenario("kick_down")
    assert plots.segment_sentence(kd.segments[0], 1) == "1. Idle, standing: 1 s in neutral."


def test_driver_segments_replayed_on_the_states_equal_the_run() -> None:
    """A live recording has no segment column: the driver stepped on its states gives it."""
    from mwm_cycles.cycles.runner import run_scenario

    sc = load_scenario("faults/drive")
    res = run_scenario(sc)
    again = plots.driver_segments(sc, res.columns)
    assert again["segment"] == list(res.columns["segment"])
    assert again["route_s"] == list(res.columns["route_s"])


def test_mwm_plot_overlay_writes_the_figures(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for mode, n in (("normal", 300), ("optimal", 260)):
        run = tmp_path / f"mode_b-{mode}"
        (run / "bag" / "analysis").mkdir(parents=True)
        cols = columns(n, mode)
        del cols["route_s"]  # no path: the overlay over time only (fast)
        pd.DataFrame(cols).to_csv(run / "bag" / "analysis" / "timeseries.csv")
        summary = {"scenario": "mode_b", "drive_mode": mode, "fuel_l": 0.07, "cycle_time_s": 3.0}
        (run / "driver_summary.json").write_text(json.dumps(summary))
    a, b = (str(tmp_path / f"mode_b-{m}") for m in ("normal", "optimal"))
    assert plot_main(["overlay", a, b]) == 0
    names = sorted(p.name for p in tmp_path.glob("mode_b-*.*"))
    assert names == [
        "mode_b-overlay-time.pdf",
        "mode_b-overlay-time.png",
        "mode_b-thesis.pdf",
        "mode_b-thesis.png",
    ]
    capsys.readouterr()
    assert plot_main(["overlay", a, str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"mwm-plot: {tmp_path}: no timeseries.csv in it, in bag/analysis/ or analysis/ "
        "(run mwm-sim run or mwm-analyze first)\n"
    )


def test_readme_figures_exist_and_stay_small() -> None:
    """The README's figures are committed copies: every one it shows exists, together they
    stay under 300 kB (src/mwm_cycles/doc/make_figures.sh makes them)."""
    import re

    here = Path(__file__).resolve().parents[1]
    readme = (here / "README.md").read_text(encoding="utf-8")
    shown = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", readme)
    assert len(shown) == 3
    sizes = [(here / p).stat().st_size for p in shown]
    assert sum(sizes) < 300_000, sizes
    assert sorted(p.name for p in (here / "doc").glob("*.png")) == sorted(
        Path(p).name for p in shown
    )


def test_mwm_plot_user_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """One line naming the file or folder and what it lacks, exit 2."""
    bad = tmp_path / "compare.json"
    cases = [
        (["thesis", str(tmp_path / "none.json")],
         f"{tmp_path / 'none.json'}: no such file (mwm-sim compare writes it)"),
        (["overlay", str(tmp_path)], "overlay: needs two runs or more (one per drive mode), got 1"),
        (["thesis", str(bad)], f"{bad}: no row with thesis numbers (Tables 6.1/6.2)"),
    ]  # fmt: skip
    bad.write_text(json.dumps([{"scenario": "kick_down", "table": None}]))
    for argv, line in cases:
        assert plot_main(argv) == 2
        assert capsys.readouterr().err == f"mwm-plot: {line}\n"


def test_a_recording_without_operator_input_says_so() -> None:
    c = columns()
    for key in ("op_accelerator_pedal", "op_joystick", "op_brake_pedal"):
        c[key] = [math.nan] * len(c["t"])
    c["active_faults"] = ["" if k < 100 else "edc_a.open" for k in range(len(c["t"]))]
    fig = plots.run_figure(c, "t", "t")
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels[0] == "engine speed\n[1/min]" and labels[-1] == "faults\nactive"
    assert legend_texts(fig)[-1] == "edc_a.open (raised: active)"
    assert (
        r"Not in the recording: accelerator pedal (lever, normal mode) $\varepsilon_\mathrm{CE}$; "
        r"joystick (lever, optimal mode) $\eta$; brake pedal $\gamma$." in texts(fig)
    )
