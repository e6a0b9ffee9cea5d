"""Machine facts are the plant's: the controller (and the cycle metrics) take them from the
plant's parameter set; `mwm-sim` follows a changed plant parameter, the graph refuses a
controller that contradicts the plant, in one line naming both keys."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mwm_bringup.run import main as graph_main
from mwm_cycles.cycles.cli import main as sim_main
from mwm_cycles.cycles.runner import MachineConfig, run_scenario
from mwm_cycles.cycles.scenario import load_scenario
from mwm_hst_controller.control.params import ControllerParams
from mwm_plant.machine import machine_facts
from mwm_plant.physics import layout as L
from mwm_plant.physics import load_params, pack
from mwm_plant.physics.engine import full_load_torque


def test_facts_are_read_from_the_plant_values() -> None:
    v = load_params()
    v.update({"engine.idle_speed_rpm": 900.0, "hst.motor_min_ratio": 0.45})
    f = machine_facts(v)
    assert (f.idle_speed_rpm, f.max_speed_rpm, f.motor_min_ratio) == (900.0, 2400.0, 0.45)
    assert f.fuel_density_kg_l == v["engine.fuel_density_kg_l"] == 0.835
    assert f.bsfc_min_g_kwh == v["engine.bsfc_min_g_kwh"] == 210.0


def test_reference_torque_is_the_peak_of_the_plants_full_load_curve() -> None:
    """SPN 544 (1 N m resolution): the peak of the kernel's own curve, not a copied 345."""
    for power_kw in (75.0, 90.0):
        v = load_params(overrides={"engine.max_power_kw": power_kw})
        p = pack(v)
        w = np.linspace(p[L.P_E_WMIN], p[L.P_E_WMAX], 20001)
        peak = max(full_load_torque(float(x), p) for x in w)
        assert machine_facts(v).reference_torque_nm == round(peak)
    assert machine_facts(load_params()).reference_torque_nm == 345.0


def test_controller_defaults_are_the_plants_facts() -> None:
    v = load_params()
    p = ControllerParams()
    assert p.engine.n_idl_rpm == v["engine.idle_speed_rpm"]
    assert p.engine.n_max_rpm == v["engine.max_speed_rpm"]
    assert p.d8.min_displacement_ratio == v["hst.motor_min_ratio"]
    assert p.normal.motor_min_ratio == p.optimal.motor_min_ratio == v["hst.motor_min_ratio"]


def test_mwm_sim_follows_the_plants_motor_min_ratio() -> None:
    """Changing ONE plant parameter: the controller's D8 map and regulation lines move with it,
    so the plant's motor reaches exactly the ratio the controller demands."""
    cfg = MachineConfig().with_overrides({"plant.hst.motor_min_ratio": 0.55})
    ctl = cfg.controller_params()
    assert ctl.d8.min_displacement_ratio == 0.55
    assert ctl.normal.motor_min_ratio == ctl.optimal.motor_min_ratio == 0.55
    # the resolved config (what sweep workers get) follows too
    assert cfg.resolved().controller_params() == ctl
    r = run_scenario(load_scenario("mode_b"), "optimal", cfg)
    assert r.completed
    demand = np.array(r.columns["ctl_motor_displacement_demand"])
    plant = np.array(r.columns["motor_displacement_ratio"])
    assert demand.min() < 0.8  # secondary regulation: the D8 map is used
    # the motor reaches the ratio the controller demands: its D8 map ends at the plant's stop.
    # Out of step (D8 map at 0.4, stop at 0.55) the motor would stop near 0.78 instead of 0.69.
    assert plant.min() == pytest.approx(demand.min(), abs=0.01)


def test_mwm_sim_refuses_a_controller_value_contradicting_the_plant(
    capsys: pytest.CaptureFixture[str],
) -> None:
    args = ["run", "mode_b", "--no-plots", "--quiet", "--param", "plant.hst.motor_min_ratio=0.45"]
    code = sim_main([*args, "--param", "controller.d8.min_displacement_ratio=0.4"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "mwm-sim: controller d8.min_displacement_ratio 0.4 differs from plant "
        "hst.motor_min_ratio 0.45"
    ]


@pytest.mark.parametrize(
    ("plant", "line"),
    [
        (
            "hst:\n      motor_min_ratio: 0.45\n",
            "mwm-graph: controller d8.min_displacement_ratio 0.4 differs from plant "
            "hst.motor_min_ratio 0.45",
        ),
        (
            "engine:\n      idle_speed_rpm: 900.0\n",
            "mwm-graph: controller engine.n_idl_rpm 850 differs from plant "
            "engine.idle_speed_rpm 900",
        ),
    ],
)
def test_graph_refuses_a_plant_the_controller_does_not_match(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], plant: str, line: str
) -> None:
    f = tmp_path / "plant.yaml"
    f.write_text("plant_node:\n  ros__parameters:\n    " + plant)
    assert graph_main(["--plant-params", str(f), "--duration", "1"]) == 2
    out = capsys.readouterr()
    assert out.err.strip().splitlines() == [line]
    assert "started" not in out.out  # refused before any node started


def test_graph_refuses_a_controller_regulation_below_the_motor_stop(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plant = tmp_path / "plant.yaml"
    plant.write_text("plant_node:\n  ros__parameters:\n    hst:\n      motor_min_ratio: 0.45\n")
    ctl = tmp_path / "controller.yaml"
    ctl.write_text(
        "controller_node:\n  ros__parameters:\n    d8:\n      min_displacement_ratio: 0.45\n"
        "    optimal:\n      motor_min_ratio: 0.45\n"
    )
    args = ["--plant-params", str(plant), "--controller-params", str(ctl), "--duration", "1"]
    assert graph_main(args) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "mwm-graph: controller normal.motor_min_ratio 0.4 is below plant hst.motor_min_ratio 0.45"
    ]


def test_graph_refuses_a_can_bridge_the_plant_does_not_match(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    f = tmp_path / "plant.yaml"
    f.write_text("plant_node:\n  ros__parameters:\n    engine:\n      max_speed_rpm: 2200.0\n")
    args = ["--controller", "can", "--real-time", "--plant-params", str(f), "--duration", "1"]
    assert graph_main(args) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        "mwm-graph: can_bridge max_speed 251.327 rad/s (2400 1/min) differs from plant "
        "engine.max_speed_rpm 2200"
    ]
