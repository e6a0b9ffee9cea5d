"""Closed-loop glue: the controller driving a plant object (e.g. ``mwm_plant.physics.Plant``).

The plant is duck-typed: ``set_command(**ActuatorCommand fields)``, ``advance(dt)`` and
``state() -> dict`` with the MachineState field names.  No ROS involved.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

from .controller import HstController, validate_operator
from .signals import OperatorCommand, PlantFeedback


class PlantLike(Protocol):
    """What :func:`run_closed_loop` needs from a plant."""

    def set_command(self, **kwargs: Any) -> None: ...

    def advance(self, dt: float) -> None: ...

    def state(self) -> dict[str, Any]: ...


OperatorFn = Callable[[float, dict[str, Any]], OperatorCommand]
"""``operator_fn(t, state) -> OperatorCommand``: the driver, given machine time and state."""


def run_closed_loop(
    plant: PlantLike,
    controller: HstController,
    operator_fn: OperatorFn,
    duration: float,
    dt: float = 0.01,
    t0: float = 0.0,
) -> list[dict[str, Any]]:
    """Run controller and plant together for ``duration`` seconds at the controller period ``dt``.

    Each step: read the plant state, ask the operator, run ``controller.update``, send the command,
    advance the plant by ``dt``.  Returns one dict per step: the plant state read at the start of
    the step plus ``"t"`` (machine time [s]) and ``"out"`` (the :class:`ControllerOutput`).
    An operator command failing :func:`validate_operator` raises ``ValueError``.
    """
    log: list[dict[str, Any]] = []
    steps = round(duration / dt)
    for k in range(steps):
        t = t0 + k * dt
        st = plant.state()
        op = operator_fn(t, st)
        validate_operator(op)
        out = controller.update(t, op, PlantFeedback.from_state(st))
        plant.set_command(**out.command_kwargs())
        plant.advance(dt)
        rec = dict(st)
        rec["t"] = t
        rec["out"] = out
        log.append(rec)
    return log
