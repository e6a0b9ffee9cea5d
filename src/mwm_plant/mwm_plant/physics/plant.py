"""`Plant`: the telehandler powertrain as a Python object around the compiled kernel.

    plant = Plant(load_params())
    plant.set_environment(slope=0.0, surface="field_path_dry")
    plant.set_command(pump_current_a=0.6, engine_speed_request=200.0, gear_request=1)
    plant.advance(0.01)          # machine seconds, fixed internal step (1 ms default)
    st = plant.state()           # MachineState field names, SI units

Faults (``mwm_common.faults`` text, README "Fault injection"): the scenario's set
(``set_environment(faults=...)``, replaced each time) and a runtime set (``inject_faults``,
``clear_faults``, ``set_runtime_faults``; each runtime fault until cleared or for a duration of
machine time). Their union (the runtime fault wins for the same TARGET.MODE) is in force at every
step (``faults.effective``: the physical ones change the kernel's inputs / parameters) and is
reported as ``active_faults`` in ``state()``.

Bad input (NaN, inf, out of range, unknown surface, a bad fault) raises ValueError naming the
field and leaves the plant untouched. Nothing non-finite ever reaches the state: the kernel is
checked after every advance and a non-finite state raises (it has not happened in the test
envelope).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from mwm_common.faults import Fault, FaultError, format_faults, mode_of, parse_faults

from . import layout as L
from .faults import Effective, effective, physical, stall_engine
from .kernel import hydraulic_energy, init_state, kinetic_energy, run
from .limits import check_environment, finite
from .packing import pack
from .params import load_params
from .surfaces import DEFAULT_TERRAIN, terrain

ENERGY_KEYS: tuple[tuple[str, int], ...] = (
    ("fuel_energy", L.X_E_FUEL),
    ("engine_work", L.X_E_ENG),
    ("engine_friction_loss", L.X_E_ENGFR),
    ("pump_loss", L.X_E_PUMP),
    ("motor_loss", L.X_E_MOTOR),
    ("line_loss", L.X_E_LINE),
    ("gearbox_loss", L.X_E_GB),
    ("differential_loss", L.X_E_DIFF),
    ("tyre_slip_loss", L.X_E_SLIP),
    ("rolling_loss", L.X_E_ROLL),
    ("drag_loss", L.X_E_DRAG),
    ("brake_loss", L.X_E_BRAKE),
    ("loading_work", L.X_E_LOAD),
)
LOSS_KEYS: tuple[str, ...] = (
    "pump_loss",
    "motor_loss",
    "line_loss",
    "gearbox_loss",
    "differential_loss",
    "tyre_slip_loss",
    "rolling_loss",
    "drag_loss",
    "brake_loss",
    "loading_work",
)

# the inputs set_environment writes
ENV_INPUTS = (L.U_SLOPE, L.U_C1, L.U_C2, L.U_C3, L.U_FR, L.U_FLOAD, L.U_PAYLOAD)

MAX_SLOPE_RAD = 0.6  # about 68 %: the largest body.max_slope_rad (limits.check_environment)


def environment_ranges(p: np.ndarray) -> dict[str, tuple[float, float]]:
    """The range of each numeric field of ``set_environment`` (SI; a work_environment outside
    it is rejected); ``limits.check_environment`` then checks the combination."""
    return {
        "slope": (-MAX_SLOPE_RAD, MAX_SLOPE_RAD),
        "rolling_resistance": (-1.0, 0.6),  # < 0: the terrain's
        "loading_force": (0.0, 2.0e5),
        "payload_mass": (0.0, 5.0 * float(p[L.P_B_M])),
    }


def _in_range(name: str, value: Any, lo: float, hi: float) -> float:
    v = finite(name, value)
    if not lo <= v <= hi:
        raise ValueError(f"{name} = {v} is out of range [{lo}, {hi}]")
    return v


class Plant:
    """One emulated machine: state, inputs and parameters of the kernel."""

    def __init__(self, params: Mapping[str, float] | None = None) -> None:
        self.params: dict[str, float] = dict(params) if params is not None else load_params()
        self.p = pack(self.params)
        self.dt = float(self.p[L.P_DT])
        self.x = np.zeros(L.NX)
        self.u = np.zeros(L.NU)
        self.y = np.zeros(L.NY)
        self._remainder = 0.0
        self.surface = DEFAULT_TERRAIN
        self.scenario_faults = ""  # the scenario's active faults (mwm_common.faults text)
        self._runtime: dict[str, tuple[Fault, float]] = {}  # key -> (fault, end time [s])
        self._merged: tuple[str, str] | None = None  # (scenario text + runtime keys, merged)
        self._applied: str | None = None  # the fault text _effect was computed for
        self._effect = Effective((), None, False)
        self._u_eff = np.zeros(L.NU)
        self.reset()

    # ------------------------------------------------------------------ set-up
    def reset(self) -> None:
        """Machine at rest at the origin, engine idling, first gear, commands zero, park brake
        released (the library default; plant_node applies it until a commander releases it).
        Every fault (scenario and runtime) is cleared."""
        self.scenario_faults = ""
        self._runtime.clear()
        self._applied = None
        init_state(self.x, self.p)
        self.u[:] = 0.0
        self.u[L.U_WREQ] = self.p[L.P_E_WIDL]
        self.u[L.U_PARK_REL] = 1.0
        self._remainder = 0.0
        self.set_environment(surface=self.surface, payload_mass=0.0)
        self.y[:] = 0.0
        run(self.x, self.u, self.p, self.y, 0)  # compiles (or loads) the kernel now, not at a tick

    def set_command(
        self,
        pump_current_a: float | None = None,
        pump_current_b: float | None = None,
        motor_current: float | None = None,
        engine_speed_request: float | None = None,
        gear_request: int | None = None,
        brake_torque_front: float | None = None,
        brake_torque_rear: float | None = None,
        diff_lock: bool | None = None,
        park_brake_release: bool | None = None,
    ) -> None:
        """Set actuator inputs (SI: A, rad/s, N m). Omitted fields keep their value.

        ``park_brake_release``: True = release pressure on (brake released), False = the
        springs apply the park brake. All fields are checked before any is applied.
        """
        p = self.p
        new = self.u.copy()
        if pump_current_a is not None:
            new[L.U_IA] = _in_range("pump_current_a", pump_current_a, 0.0, p[L.P_A_EDC_IMAX])
        if pump_current_b is not None:
            new[L.U_IB] = _in_range("pump_current_b", pump_current_b, 0.0, p[L.P_A_EDC_IMAX])
        if motor_current is not None:
            new[L.U_IM] = _in_range("motor_current", motor_current, 0.0, p[L.P_A_D8_IMAX])
        if engine_speed_request is not None:
            new[L.U_WREQ] = _in_range(
                "engine_speed_request", engine_speed_request, 0.0, 1.2 * p[L.P_E_WMAX]
            )
        if gear_request is not None:
            g = finite("gear_request", gear_request)
            if g not in (0.0, 1.0, 2.0):
                raise ValueError(f"gear_request must be 0 (keep), 1 or 2, got {gear_request!r}")
            new[L.U_GEAR_REQ] = g
        if brake_torque_front is not None:
            new[L.U_TBF] = _in_range("brake_torque_front", brake_torque_front, 0.0, p[L.P_W_TBMAX])
        if brake_torque_rear is not None:
            new[L.U_TBR] = _in_range("brake_torque_rear", brake_torque_rear, 0.0, p[L.P_W_TBMAX])
        if diff_lock is not None:
            new[L.U_DIFF_REQ] = 1.0 if bool(diff_lock) else 0.0
        if park_brake_release is not None:
            new[L.U_PARK_REL] = 1.0 if bool(park_brake_release) else 0.0
        self.u[:] = new

    def set_environment(
        self,
        slope: float | None = None,
        surface: str | None = None,
        rolling_resistance: float | None = None,
        loading_force: float | None = None,
        payload_mass: float | None = None,
        faults: str | None = None,
    ) -> None:
        """Slope [rad], terrain name, f_r override (< 0: the terrain's), loading force [N],
        payload [kg]. Omitted fields keep their value; all are checked before any applies, the
        combination against the machine's envelope (``limits.check_environment``: maximum
        payload and slope, a slope the machine can stand on with that payload there)."""
        new = self.u.copy()
        surf = self.surface
        ranges = environment_ranges(self.p)
        new_faults = self.scenario_faults
        if faults is not None:
            new_faults = format_faults(parse_faults(faults))  # FaultError names a bad fault
        if slope is not None:
            new[L.U_SLOPE] = _in_range("slope", slope, *ranges["slope"])
        if surface is not None:
            t = terrain(str(surface))
            surf = t.name
            bk = t.burckhardt
            new[L.U_C1], new[L.U_C2], new[L.U_C3] = bk.c1, bk.c2, bk.c3
            new[L.U_FR] = t.rolling_resistance
        if rolling_resistance is not None:
            fr = _in_range("rolling_resistance", rolling_resistance, *ranges["rolling_resistance"])
            new[L.U_FR] = fr if fr >= 0.0 else terrain(surf).rolling_resistance
        if loading_force is not None:
            new[L.U_FLOAD] = _in_range("loading_force", loading_force, *ranges["loading_force"])
        if payload_mass is not None:
            new[L.U_PAYLOAD] = _in_range("payload_mass", payload_mass, *ranges["payload_mass"])
        check_environment(float(new[L.U_SLOPE]), surf, float(new[L.U_PAYLOAD]), self.p)
        self.u[:] = new
        self.surface = surf
        self.scenario_faults = new_faults

    # ------------------------------------------------------------------ faults
    def inject_faults(self, text: str, duration: float = 0.0) -> str:
        """Add runtime faults (replacing one of the same TARGET.MODE) from now on, for
        ``duration`` machine seconds (0 = until cleared); returns the runtime set's text.
        FaultError (a ValueError) for a bad text or duration, nothing changed."""
        faults = parse_faults(text)
        d = _in_range("duration", duration, 0.0, 1.0e9)
        end = self.time + d if d > 0.0 else math.inf
        for f in faults:
            self._runtime[f.key] = (f, end)
        return self.runtime_faults

    def clear_faults(self, text: str = "") -> str:
        """Remove runtime faults by TARGET.MODE (a value is ignored); '' removes all. Returns
        the runtime set's text. An unknown fault name raises FaultError."""
        keys = []
        for part in text.split(";"):
            name = part.partition("=")[0].strip()
            if name:
                target, _, mode = name.rpartition(".")
                if not target:
                    raise FaultError(f"fault '{name}': expected TARGET.MODE, e.g. edc_a.open")
                mode_of(target, mode)  # FaultError naming what is allowed
                keys.append(f"{target}.{mode}")
        if not text.strip():
            self._runtime.clear()
        for k in keys:
            self._runtime.pop(k, None)
        return self.runtime_faults

    def set_runtime_faults(self, text: str) -> str:
        """Replace the whole runtime set (each fault until cleared); '' clears it."""
        faults = parse_faults(text)
        self._runtime = {f.key: (f, math.inf) for f in faults}
        return self.runtime_faults

    @property
    def runtime_faults(self) -> str:
        """The runtime faults in force now (canonical text)."""
        t = self.time
        return format_faults(f for f, end in self._runtime.values() if t < end)

    @property
    def active_faults(self) -> str:
        """Every fault in force now: the scenario's and the runtime ones (canonical text)."""
        if not self._runtime:
            return self.scenario_faults
        t = self.time
        live = tuple(k for k, (_, end) in self._runtime.items() if t < end)
        key = self.scenario_faults + "|" + ";".join(live)
        if self._merged is None or self._merged[0] != key:
            faults = [*parse_faults(self.scenario_faults), *(self._runtime[k][0] for k in live)]
            self._merged = (key, format_faults(faults))
        return self._merged[1]

    def _apply_faults(self) -> tuple[np.ndarray, np.ndarray]:
        """The (u, p) the kernel runs on under the faults in force now; a starting
        engine.stall stalls the engine."""
        text = self.active_faults
        if text != self._applied:
            prev = self._effect.stall if self._applied is not None else False
            self._effect = effective(physical(text), self.p)
            self._applied = text
            if self._effect.stall and not prev:
                stall_engine(self.x, self.p)
        eff = self._effect
        u = self.u
        if eff.currents:
            u = self._u_eff
            u[:] = self.u
            for slot, current in eff.currents:
                u[slot] = current
        return u, (self.p if eff.p is None else eff.p)

    def _steps_to_fault_end(self) -> int:
        """Steps until the next runtime fault ends (a large number when none does)."""
        t = self.time
        ends = [end for _, end in self._runtime.values() if t < end < math.inf]
        if not ends:
            return 1 << 62
        return max(1, math.ceil((min(ends) - t) / self.dt - 1e-9))

    # ------------------------------------------------------------------ running
    def step(self, n: int = 1) -> None:
        """Advance n fixed steps."""
        if n < 0:
            raise ValueError("n must be >= 0")
        n = int(n)
        if not self._runtime and not self.scenario_faults and self._applied in (None, ""):
            run(self.x, self.u, self.p, self.y, n)  # no fault: the plain arrays
        else:
            while n > 0:  # the fault set changes only between these pieces
                m = min(n, self._steps_to_fault_end())
                u, p = self._apply_faults()
                run(self.x, u, p, self.y, m)
                n -= m
        if not np.all(np.isfinite(self.x)):
            raise FloatingPointError(f"non-finite plant state at t = {self.time:.3f} s")

    def advance(self, duration: float) -> int:
        """Advance by ``duration`` machine seconds in fixed steps; the fraction of a step
        left over is carried to the next call, so repeated calls never drift. Returns the
        number of steps taken."""
        d = _in_range("duration", duration, 0.0, 1.0e6)
        total = self._remainder + d
        n = int(math.floor(total / self.dt + 1e-9))
        self._remainder = total - n * self.dt
        if n:
            self.step(n)
        return n

    @property
    def time(self) -> float:
        return float(self.x[L.X_TIME])

    @property
    def step_s(self) -> float:
        """The fixed integration step [s] (``sim.step_s``; set at construction only)."""
        return self.dt

    @property
    def idle_speed(self) -> float:
        """Engine idle speed [rad/s] (``engine.idle_speed_rpm``): the safe engine request."""
        return float(self.p[L.P_E_WIDL])

    def set_params(self, values: Mapping[str, float]) -> None:
        """New validated parameter values at run time; the step cannot change (ValueError)."""
        packed = pack(values)
        if float(packed[L.P_DT]) != self.dt:
            raise ValueError("'sim.step_s' can only be set at start-up")
        self.params = dict(values)
        self.p[:] = packed
        self._applied = None  # the fault parameters are derived from p

    def environment_snapshot(self) -> tuple[np.ndarray, str]:
        """The environment inputs (slope, terrain, f_r, loading force, payload), for
        ``restore_environment``."""
        return self.u[list(ENV_INPUTS)].copy(), self.surface

    def restore_environment(self, snapshot: tuple[np.ndarray, str]) -> None:
        values, self.surface = snapshot
        self.u[list(ENV_INPUTS)] = values

    @property
    def park_brake_applied(self) -> bool:
        """True while the park brake is commanded on or still holds torque."""
        return bool(self.u[L.U_PARK_REL] < 0.5 or self.x[L.X_PARK_T] > 0.0)

    @property
    def stalled(self) -> bool:
        return bool(self.x[L.X_STALLED] > 0.5)

    # ------------------------------------------------------------------ outputs
    def energy(self) -> dict[str, float]:
        """Energy bookkeeping since reset [J] and the balance residual."""
        x = self.x
        e = {name: float(x[i]) for name, i in ENERGY_KEYS}
        ke = float(kinetic_energy(x, self.p))
        eh = float(hydraulic_energy(x, self.p))
        e["kinetic_energy"] = ke
        e["potential_energy"] = float(x[L.X_E_POT])
        e["hydraulic_energy"] = eh
        stored = ke + eh - float(x[L.X_E_KE0]) + e["potential_energy"]
        e["balance_error"] = e["engine_work"] - sum(e[k] for k in LOSS_KEYS) - stored
        return e

    def state(self) -> dict[str, Any]:
        """The measured state with the field names of mwm_interfaces/MachineState (SI)."""
        x, y, p = self.x, self.y, self.p
        we = float(x[L.X_WE])
        zp, zm = float(x[L.X_ZP]), float(x[L.X_ZM])
        gear = int(round(x[L.X_GEAR]))
        return {
            "sim_time": float(x[L.X_TIME]),
            "engine_speed": we,
            "engine_speed_demand": float(y[L.Y_WDE]),
            "engine_torque": float(y[L.Y_TID]),
            "engine_load_torque": float(y[L.Y_TLOAD]),
            "engine_power": float(y[L.Y_TID]) * we,
            "fuel_rack": float(x[L.X_RACK]),
            "fuel_rate": float(y[L.Y_FUEL_RATE]),
            "fuel_used": float(x[L.X_FUEL]),
            "specific_fuel_consumption": float(y[L.Y_BSFC]),
            "engine_stalled": bool(x[L.X_STALLED] > 0.5),
            "pump_displacement_ratio": zp,
            "motor_displacement_ratio": zm,
            "pump_displacement": zp * float(p[L.P_H_DP]),
            "motor_displacement": zm * float(p[L.P_H_DM]),
            "pressure_a": float(x[L.X_PA]),
            "pressure_b": float(x[L.X_PB]),
            "pump_flow": float(y[L.Y_QP]),
            "motor_speed": float(x[L.X_WM]),
            "motor_torque": float(y[L.Y_TM]),
            "pump_torque": float(y[L.Y_TP]),
            "relief_valve_open": bool(y[L.Y_RELIEF] > 0.5),
            "pressure_override_active": bool(y[L.Y_PCOR] > 0.5),
            "gear": gear,
            "gear_target": int(round(x[L.X_GEAR_TGT])),
            "diff_locked": bool(x[L.X_DIFF] > 0.5),
            "gearbox_output_speed": float(y[L.Y_WGB]),
            "gearbox_output_torque": float(y[L.Y_TGB]),
            "front_axle_speed": float(x[L.X_WF]),
            "rear_axle_speed": float(x[L.X_WR]),
            "front_axle_torque": float(y[L.Y_TF]),
            "rear_axle_torque": float(y[L.Y_TR]),
            "front_slip": float(y[L.Y_SF]),
            "rear_slip": float(y[L.Y_SR]),
            "front_tractive_force": float(y[L.Y_FF]),
            "rear_tractive_force": float(y[L.Y_FR]),
            "front_normal_force": float(y[L.Y_ZF]),
            "rear_normal_force": float(y[L.Y_ZR]),
            "front_brake_torque": float(y[L.Y_BF]),
            "rear_brake_torque": float(y[L.Y_BR]),
            "park_brake_applied": self.park_brake_applied,
            "park_brake_torque": float(x[L.X_PARK_T]),
            "position": float(x[L.X_POS]),
            "distance": float(x[L.X_DIST]),
            "velocity": float(x[L.X_V]),
            "acceleration": float(x[L.X_ACC]),
            "slope": float(self.u[L.U_SLOPE]),
            "total_mass": float(p[L.P_B_M] + x[L.X_PAYLOAD]),
            "payload_mass": float(x[L.X_PAYLOAD]),
            "loading_force": float(self.u[L.U_FLOAD]),
            "drag_force": float(y[L.Y_FAR]),
            "energy": self.energy(),
            "active_faults": self.active_faults,
        }
