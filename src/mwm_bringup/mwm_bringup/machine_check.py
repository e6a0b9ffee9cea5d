"""The graph's start-up cross-check: the controller agrees with the plant it is to drive.

The plant's parameter file (``--plant-params``, default the packaged ``plant.yaml``) describes
the machine; the controller's parameter file (``--controller-params``, default the packaged
``config/controller.yaml``), or the CAN bridge's (``--can-params``) with ``--controller can``,
must not contradict it (:mod:`mwm_plant.machine`: idle and maximum
engine speed, the motor's minimum displacement ratio). The nodes run in separate processes and
cannot follow one another, so a mismatch is refused before any node starts, in one line naming
both keys: ``controller d8.min_displacement_ratio 0.4 differs from plant hst.motor_min_ratio
0.45``. No ROS import.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .graph import GraphConfig

if TYPE_CHECKING:
    from mwm_plant.machine import MachineFacts


def graph_mismatches(cfg: GraphConfig) -> list[str]:
    """Every disagreement between the plant and the controller of ``cfg`` (empty: none).
    A missing or invalid parameter file raises ValueError naming it."""
    from mwm_hst_controller.control.params import (
        control_schema,
        default_params_path,
        file_control_values,
        machine_mismatches,
    )
    from mwm_plant.machine import machine_facts
    from mwm_plant.physics import load_params

    facts = machine_facts(load_params(cfg.plant_params) if cfg.plant_params else load_params())
    if cfg.controller == "can":
        return _bridge_mismatches(cfg, facts)
    path = cfg.controller_params or default_params_path()
    # what the node will run with: the file's values over the packaged defaults
    ctl = {**control_schema().defaults(), **file_control_values(path, check=False)}
    bad = machine_mismatches(ctl, facts)
    if not bad:
        file_control_values(path)  # the controller's own checks (ranges, orderings)
    return bad


def _bridge_mismatches(cfg: GraphConfig, facts: MachineFacts) -> list[str]:
    from mwm_can_bridge.params import SCHEMA, machine_mismatches
    from mwm_common.schema import load_section

    values = load_section(cfg.can_params, "can_bridge_node") if cfg.can_params else {}
    return machine_mismatches(SCHEMA.validate(values, source=cfg.can_params), facts)
