"""mwm_common.diagnostics: counts per topic and the losses since the last report."""

from mwm_common.counters import SequenceGaps
from mwm_common.diagnostics import LossReport, Status, topic_counts


def _gaps(*seqs: int) -> SequenceGaps:
    g = SequenceGaps()
    for s in seqs:
        g.add(s)
    return g


def test_topic_counts_per_topic_in_order() -> None:
    gaps = {"machine_state": _gaps(1, 2, 5), "operator_input": _gaps(1)}
    assert topic_counts(gaps) == {
        "machine_state.received": "3",
        "machine_state.lost": "2",
        "operator_input.received": "1",
        "operator_input.lost": "0",
    }
    assert list(topic_counts(gaps, sep="_"))[:2] == ["machine_state_received", "machine_state_lost"]


def test_loss_report_names_only_new_losses() -> None:
    g = _gaps(1, 4)  # 2 lost
    report = LossReport()
    assert report.since_last({"a": g}) == {"a": 2}
    assert report.since_last({"a": g}) == {}  # nothing new
    g.add(5)
    g.add(9)  # 3 more
    assert report.since_last({"a": g, "b": _gaps(1)}) == {"a": 3}


def test_status_defaults_ok() -> None:
    s = Status("n")
    assert (s.level, s.message, s.values, s.hardware_id) == (0, "ok", {}, "")
