"""Parameter file: defaults of Table A.1, validation errors that name the key."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from mwm_plant.physics import ParameterError, default_params_path, load_params, pack
from mwm_plant.physics import layout as L
from mwm_plant.physics.params import SCHEMA, load_file, to_yaml, unit_of


def test_default_file_is_complete_and_matches_schema() -> None:
    values = load_file(default_params_path())
    assert set(values) == {s.key for s in SCHEMA}
    for s in SCHEMA:
        assert values[s.key] == s.default, s.key


def test_table_a1_values() -> None:
    v = load_params()
    assert v["body.mass_kg"] == 7000.0
    assert v["body.cog_to_front_axle_m"] == 1.5 and v["body.cog_height_m"] == 0.7
    assert v["body.drag_coefficient"] == 0.9 and v["body.frontal_area_m2"] == 5.0
    assert v["wheels.radius_m"] == 0.5 and v["wheels.inertia_kgm2"] == 100.0
    assert v["differential.final_ratio"] == 20.0 and v["differential.efficiency"] == 0.9
    assert v["gearbox.ratio_1"] == 3.5 and v["gearbox.ratio_2"] == 1.0
    assert v["engine.max_power_kw"] == 75.0 and v["engine.max_speed_rpm"] == 2400.0
    assert v["engine.idle_speed_rpm"] == 850.0 and v["engine.min_speed_rpm"] == 650.0
    assert v["engine.bsfc_min_g_kwh"] == 210.0 and v["engine.rack_time_constant_s"] == 0.1
    assert v["engine.brake_power_max_pct"] == 60.0 and v["engine.brake_power_min_pct"] == 10.0
    p = pack(v)
    assert p[L.P_H_DP] == pytest.approx(78e-6 / (2 * 3.141592653589793))
    assert p[L.P_E_WIDL] == pytest.approx(850 * 3.141592653589793 / 30)


def _write(tmp_path: Path, tree: dict) -> Path:
    f = tmp_path / "p.yaml"
    f.write_text(yaml.safe_dump({"plant_node": {"ros__parameters": tree}}))
    return f


def test_unknown_key_named(tmp_path: Path) -> None:
    f = _write(tmp_path, {"engine": {"max_power_kw": 80.0, "turbo_boost": 1.0}})
    with pytest.raises(ParameterError, match="engine.turbo_boost"):
        load_params(f)


def test_out_of_range_named(tmp_path: Path) -> None:
    f = _write(tmp_path, {"actuators": {"pcor_start_pressure_bar": 400.0}})
    with pytest.raises(ParameterError, match="actuators.pcor_start_pressure_bar.*out of range"):
        load_params(f)


def test_wrong_type_named(tmp_path: Path) -> None:
    f = _write(tmp_path, {"body": {"mass_kg": "heavy"}})
    with pytest.raises(ParameterError, match="body.mass_kg.*number"):
        load_params(f)


def test_missing_key_named_for_complete_file(tmp_path: Path) -> None:
    tree = yaml.safe_load(to_yaml(load_params()))["plant_node"]["ros__parameters"]
    del tree["wheels"]["radius_m"]
    f = _write(tmp_path, tree)
    with pytest.raises(ParameterError, match="missing parameter 'wheels.radius_m'"):
        load_file(f, require_all=True)


def test_broken_yaml_and_missing_file(tmp_path: Path) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text("plant_node: {ros__parameters: [1, 2")
    with pytest.raises(ParameterError, match="not valid YAML"):
        load_params(f)
    with pytest.raises(ParameterError, match="not found"):
        load_params(tmp_path / "nope.yaml")


def test_inconsistent_values_named(tmp_path: Path) -> None:
    f = _write(tmp_path, {"engine": {"idle_speed_rpm": 600.0}})
    with pytest.raises(ParameterError, match="engine.idle_speed_rpm"):
        load_params(f)


def test_partial_override_and_roundtrip(tmp_path: Path) -> None:
    f = _write(tmp_path, {"body": {"mass_kg": 8000.0}})
    v = load_params(f)
    assert v["body.mass_kg"] == 8000.0 and v["wheels.radius_m"] == 0.5
    g = tmp_path / "full.yaml"
    g.write_text(to_yaml(v))
    assert load_file(g) == v


def test_units_and_si_factors_from_the_key_suffix() -> None:
    """The unit and the factor to SI follow from the key's suffix (longest suffix wins)."""
    assert unit_of("engine.max_power_kw") == ("kW", 1000.0)
    assert unit_of("hst.check_valve_conductance_lpm_bar")[0] == "(l/min)/bar"
    assert unit_of("engine.fuel_density_kg_l") == ("kg/l", 1000.0)
    assert unit_of("hst.friction_speed_scale_rad_s") == ("rad/s", 1.0)
    assert unit_of("gearbox.ratio_1") == ("", 1.0)
    p = pack(load_params())
    assert p[L.P_E_PMAX] == 75000.0
    assert p[L.P_E_RHO] == pytest.approx(835.0)  # kg/m^3
    assert p[L.P_H_PREL] == pytest.approx(420e5)  # Pa
    assert p[L.P_A_EDC_I1] == pytest.approx(0.82)  # A
    assert p[L.P_E_BRMAX] == pytest.approx(0.6)  # 60 % of P_max
    assert p[L.P_H_KCV] == pytest.approx(50e-3 / 60 / 1e5)  # m^3/(s Pa)
    assert p[L.P_H_VLINE] == pytest.approx(1e-3)  # 1 l in m^3


def test_every_parameter_has_its_slot_in_schema_order() -> None:
    """layout.P_INDEX follows the schema; the named slots and the derived ones are distinct."""
    assert list(L.P_INDEX) == SCHEMA.keys()
    assert list(L.P_INDEX.values()) == list(range(len(SCHEMA)))
    names = [n for n in dir(L) if n.startswith("P_") and n != "P_INDEX"]
    slots = [getattr(L, n) for n in names]
    assert len(set(slots)) == len(slots) and max(slots) == L.NP - 1
    assert L.P_E_WIDL == L.P_INDEX["engine.idle_speed_rpm"]


def test_step_is_start_up_only() -> None:
    assert SCHEMA["sim.step_s"].read_only
    assert not SCHEMA["body.mass_kg"].read_only
