"""Offline closed loop: scenario driver + HstController + Plant at 100 Hz, recorded.

Per 10 ms tick, in the order of the live graph's lockstep contract (so that a lockstep run
through the ROS graph gives the same result):

1. read the plant state at t_k;
2. the scenario driver computes the operator input and the work environment from that state,
   the environment with the scenario's faults active then (``scenario_faults.FaultSchedule``);
3. ``plant.set_environment(env)``;
4. ``controller.update(t_k, operator input, feedback)``, the feedback what the controller's
   sensors read in that state under its ``active_faults`` (``SensorReader``, as
   controller_node);
5. ``plant.set_command(...)`` with every field of the controller's command (the park brake
   release too, as plant_node applies each ActuatorCommand), ``plant.advance(0.01)``.

The run ends when the scenario is done (completed, or failed: engine stalled / time limit). The
recorded time series has one row per tick: ``t`` (since the scenario start), every
MachineState field (the energy balance flattened as ``energy_*``), the operator input
(``op_*``), the work environment sent (``env_*``), the controller's actuator command
(``cmd_*``) and status (``ctl_*``), and the driver's ``route_s``, ``segment``, ``phase`` and
``target_speed``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from mwm_common.lockstep import TICK_S, tick_time
from mwm_hst_controller.control import (
    ControllerParams,
    HstController,
    validate_operator,
)
from mwm_hst_controller.control.params import (
    file_control_values,
    params_for_machine,
    params_to_flat,
)
from mwm_hst_controller.control.sensors import SensorReader
from mwm_plant.machine import machine_facts
from mwm_plant.physics.params import SCHEMA as PLANT_SPECS
from mwm_plant.physics.params import load_params

from .metrics import summarize
from .operator import DriverStep, StopRecord, make_driver
from .scenario import Scenario
from .scenario_faults import FaultSchedule

DT = TICK_S  # controller / operator period [s] (100 Hz): the lockstep tick

ProgressFn = Callable[[float, float], None]
"""``progress(t, time_limit)`` called about once per simulated second."""


# ---------------------------------------------------------------------------------------------
# machine configuration: parameter files and overrides (picklable, for process pools / Dask)
# ---------------------------------------------------------------------------------------------


def classify_param_file(path: str | Path) -> set[str]:
    """Which node sections a ROS 2 parameter file holds: {'plant'}, {'controller'} or both."""
    try:
        doc = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise ValueError(f"{path}: cannot read parameter file: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ValueError(f"{path}: not valid YAML: {exc}") from None
    if not isinstance(doc, Mapping):
        raise ValueError(f"{path}: a parameter file must be a mapping")
    kinds = set()
    for key in doc:
        name = str(key).rsplit("/", 1)[-1]
        if name == "plant_node":
            kinds.add("plant")
        elif name == "controller_node":
            kinds.add("controller")
    if not kinds:
        raise ValueError(
            f"{path}: no 'plant_node' or 'controller_node' section (ROS 2 parameter file layout)"
        )
    return kinds


def split_overrides(overrides: Mapping[str, float]) -> tuple[dict[str, float], dict[str, float]]:
    """Split ``{"optimal.n_ps_rpm": 1200, "plant.body.mass_kg": 7500}`` into (plant, controller).

    A key may carry the prefix ``plant.`` or ``controller.``; without it, controller keys are
    tried first, then the plant's. Unknown keys raise ValueError.
    """
    ctl_keys = set(params_to_flat(ControllerParams()))
    plant: dict[str, float] = {}
    ctl: dict[str, float] = {}
    for key, value in overrides.items():
        if key.startswith("plant."):
            k = key[len("plant.") :]
            if k not in PLANT_SPECS:
                raise ValueError(f"unknown plant parameter '{k}'")
            plant[k] = float(value)
        elif key.startswith("controller."):
            k = key[len("controller.") :]
            if k not in ctl_keys:
                raise ValueError(f"unknown controller parameter '{k}'")
            ctl[k] = float(value)
        elif key in ctl_keys:
            ctl[key] = float(value)
        elif key in PLANT_SPECS:
            plant[key] = float(value)
        else:
            raise ValueError(
                f"unknown parameter '{key}' (neither a controller key like 'optimal.n_ps_rpm' "
                "nor a plant key like 'engine.max_power_kw')"
            )
    return plant, ctl


def parameter_value(key: str, config: MachineConfig | None = None) -> float:
    """The value a parameter has in ``config`` (default: the default machine)."""
    cfg = config or MachineConfig()
    plant, ctl = split_overrides({key: 0.0})
    if ctl:
        k = next(iter(ctl))
        return params_to_flat(cfg.controller_params())[k]
    k = next(iter(plant))
    return float(cfg.plant_params()[k])


@dataclass(frozen=True)
class MachineConfig:
    """Plant and controller parameter files plus dotted overrides."""

    param_files: tuple[str, ...] = ()
    overrides: tuple[tuple[str, float], ...] = ()

    def with_overrides(self, values: Mapping[str, float]) -> MachineConfig:
        """A copy with more overrides (keys canonicalised to ``plant.*`` / ``controller.*``)."""
        merged = dict(self.overrides)
        plant, ctl = split_overrides(values)
        merged.update({f"plant.{k}": v for k, v in plant.items()})
        merged.update({f"controller.{k}": v for k, v in ctl.items()})
        return MachineConfig(self.param_files, tuple(sorted(merged.items())))

    def resolved(self) -> MachineConfig:
        """The same machine without files: every plant value and every controller value set
        (by a file or an override) as an override, so that a worker process (or a Dask worker on
        another host) needs no parameter files. Controller values not set stay unset: they
        follow the plant (its idle and maximum speed, its motor's minimum ratio), also when a
        sweep varies it."""
        values: dict[str, float] = {f"plant.{k}": float(v) for k, v in self.plant_params().items()}
        values.update({f"controller.{k}": float(v) for k, v in self._controller_set().items()})
        return MachineConfig((), tuple(sorted(values.items())))

    def _files(self, kind: str) -> list[str]:
        return [f for f in self.param_files if kind in classify_param_file(f)]

    def plant_params(self) -> dict[str, float]:
        plant, _ = split_overrides(dict(self.overrides))
        return load_params(*self._files("plant"), overrides=plant or None)

    def _controller_set(self) -> dict[str, Any]:
        """The controller values set by the files and the overrides (the rest follow the plant)."""
        flat: dict[str, Any] = {}
        for f in self._files("controller"):
            flat.update(file_control_values(f))
        _, ctl_over = split_overrides(dict(self.overrides))
        flat.update(ctl_over)
        return flat

    def controller_params(self, plant: Mapping[str, float] | None = None) -> ControllerParams:
        """The controller of this machine: values not set follow the plant's machine facts; a
        value set that contradicts the plant is refused naming both keys (MachineMismatch).
        ``plant``: this config's plant values when already loaded."""
        values = self.plant_params() if plant is None else plant
        return params_for_machine(self._controller_set(), machine_facts(values))


# ---------------------------------------------------------------------------------------------
# the run
# ---------------------------------------------------------------------------------------------


@dataclass
class RunResult:
    scenario: Scenario
    drive_mode: str
    status: str
    columns: dict[str, list[Any]]
    stops: list[StopRecord]
    summary: dict[str, Any]
    wall_s: float
    config: MachineConfig = field(default_factory=MachineConfig)

    @property
    def completed(self) -> bool:
        return self.status == "completed"

    def frame(self) -> Any:
        """The time series as a pandas DataFrame."""
        import pandas as pd

        return pd.DataFrame(self.columns)


class Recorder:
    """Row values in a list per tick (the key order is fixed by the first row); columns at the
    end. Cheaper than a dict per row."""

    def __init__(self) -> None:
        self.keys: list[str] = []
        self.rows: list[list[Any]] = []

    def add(self, st: Mapping[str, Any], step: Any, out: Any) -> None:
        energy = st["energy"]
        op = step.op.as_dict(stamp=False)
        env = step.env.as_dict(stamp=False)
        cmd = out.command_kwargs() if out is not None else {}
        status = out.status.as_dict(stamp=False) if out is not None else {}
        if not self.rows:
            self.keys = (
                ["t"]
                + [k for k in st if k != "energy"]
                + [f"energy_{k}" for k in energy]
                + [f"op_{k}" for k in op]
                + [f"env_{k}" for k in env]
                + [f"cmd_{k}" for k in cmd]
                + [f"ctl_{k}" for k in status]
                + (
                    [
                        "ctl_hold_brake_active",
                        "ctl_direction_change_pending",
                        "ctl_sensor_fault",
                        "ctl_stroke_fault",
                    ]
                    if out
                    else []
                )
                + ["route_s", "segment", "phase", "target_speed"]
            )
        row = [step.t]
        row += [v for k, v in st.items() if k != "energy"]
        row += energy.values()
        row += op.values()
        row += env.values()
        row += cmd.values()
        row += status.values()
        if out is not None:
            row += [out.hold_brake_active, out.direction_change_pending, out.sensor_fault]
            row += [out.stroke_fault]
        row += [step.route_s, step.segment, step.phase, step.target_speed]
        if len(row) != len(self.keys):
            raise RuntimeError("recorder: the row layout changed during the run")
        self.rows.append(row)

    @property
    def columns(self) -> dict[str, list[Any]]:
        if not self.rows:
            return {}
        cols = zip(*self.rows, strict=True)
        return {k: list(c) for k, c in zip(self.keys, cols, strict=True)}


def with_faults(faults: FaultSchedule, step: DriverStep, state: Mapping[str, Any]) -> DriverStep:
    """The driver's step with the scenario's faults active at its time in its environment."""
    env = faults.environment(step.t, state, step.env)
    return step if env is step.env else replace(step, env=env)


def run_scenario(
    scenario: Scenario,
    drive_mode: str | None = None,
    config: MachineConfig | None = None,
    *,
    record: bool = True,
    progress: ProgressFn | None = None,
) -> RunResult:
    """Run ``scenario`` offline in ``drive_mode`` (default: the scenario's) on the machine of
    ``config`` (default: the packaged plant and controller parameters)."""
    t_wall = time.perf_counter()
    scenario = scenario.with_drive_mode(drive_mode)
    cfg = config or MachineConfig()
    plant_values = cfg.plant_params()
    from mwm_plant.physics.plant import Plant  # numba: the driver node imports this module

    plant = Plant(plant_values)
    controller = HstController(cfg.controller_params(plant_values))
    driver = make_driver(scenario, dt=DT)
    faults = FaultSchedule(scenario.faults)
    sensors = SensorReader()
    rec = Recorder()
    first: dict[str, Any] | None = None
    last: dict[str, Any] | None = None
    k = 0
    out = None
    next_report = 1.0
    while True:
        t = tick_time(k, DT)  # what a lockstep node computes from the stamp of tick k
        st = plant.state()
        if first is None:
            first = st
        step = with_faults(faults, driver.step(t, st), st)
        if step.done:
            last = st
            if record:
                rec.add(st, step, out)
            break
        plant.set_environment(**step.env.as_dict(stamp=False))
        validate_operator(step.op)
        out = controller.update(t, step.op, sensors.feedback(st))
        plant.set_command(**out.command_kwargs())
        if record:
            rec.add(st, step, out)
        plant.advance(DT)
        k += 1
        if progress is not None and step.t >= next_report:
            progress(step.t, scenario.time_limit_s)
            next_report += 1.0
    assert first is not None and last is not None
    columns = rec.columns
    facts = machine_facts(plant_values)
    summary = summarize(
        scenario, driver.status, first, last, columns, driver.stops, facts, plant_values
    )
    wall = time.perf_counter() - t_wall
    summary["wall_time_s"] = wall
    return RunResult(
        scenario, scenario.drive_mode, driver.status, columns, driver.stops, summary, wall, cfg
    )
