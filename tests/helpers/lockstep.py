"""The probe's side of the lockstep contract in graph tests, and the offline reference run.

answer = StampedAnswers(probe, lambda k: operator_input(operator(k)), probe.pub_op.publish)
probe.wait_for(lambda: len(answer.sent) > TICKS, timeout=180, action=answer, every=0.001)
off = offline_run(operator, TICKS)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from helpers.ros_probe import RosProbe
from mwm_common.lockstep import ns_of, tick_time
from mwm_common.ros_messages import to_msg
from mwm_hst_controller.control import HstController, OperatorCommand, PlantFeedback
from mwm_interfaces.msg import OperatorInput
from mwm_plant.physics import Plant


def key_of(state: Any) -> int:
    """The stamp of a machine_state [ns]."""
    return ns_of(state.header.stamp)


def operator_input(op: OperatorCommand) -> OperatorInput:
    """The OperatorInput message of an operator command (every field)."""
    return to_msg(op)


class StampedAnswers:
    """Called repeatedly (a ``wait_for`` action): for each new machine_state the probe received
    (from index ``start`` on), publish ``make(k)`` stamped like the state (tick k = stamp /
    10 ms); a repeated state (the plant asking again) gets the same message again."""

    def __init__(
        self,
        probe: RosProbe,
        make: Callable[[int], Any],
        publish: Callable[[Any], None],
        start: int = 0,
    ) -> None:
        self.probe, self.make, self.publish, self.start = probe, make, publish, start
        self.sent: dict[int, Any] = {}
        self.seen = 0

    def __call__(self) -> None:
        new = self.probe.states[self.start + self.seen :]
        self.seen += len(new)
        for s in new:
            key = key_of(s)
            if key not in self.sent:
                m = self.make(round(key / 1e7))
                m.header.stamp = s.header.stamp
                self.sent[key] = m
            self.publish(self.sent[key])


def offline_run(operator: Callable[[int], OperatorCommand], ticks: int) -> dict[str, Any]:
    """Plant + HstController in this process for ``ticks`` ticks: the state at the end."""
    pl = Plant()
    ctl = HstController()
    for k in range(ticks):
        st = pl.state()
        out = ctl.update(tick_time(k), operator(k), PlantFeedback.from_state(st))
        pl.set_command(**out.command_kwargs())
        pl.advance(0.01)
    return pl.state()
