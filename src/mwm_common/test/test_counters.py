"""mwm_common.counters.SequenceGaps: lost messages from publication sequence numbers."""

from mwm_common.counters import SequenceGaps


def test_one_publisher_gaps_are_exact() -> None:
    g = SequenceGaps()
    for seq in [1, 2, 3, 7, 8, 20]:
        g.add(seq)
    assert (g.received, g.lost) == (6, 3 + 11)


def test_two_interleaved_publishers_without_loss_count_nothing() -> None:
    g = SequenceGaps()
    a, b = iter(range(100, 200)), iter(range(5, 105))
    for _ in range(100):
        g.add(next(a), publishers=2)
        g.add(next(b), publishers=2)
    assert (g.received, g.lost) == (200, 0)


def test_two_publishers_with_loss_total_is_kept() -> None:
    g = SequenceGaps()
    seqs = [50, 55, 51, 56, 62, 57, 63]  # stream A 50, 51, 62, 63 (10 lost); B 55, 56, 57
    for s in seqs:
        g.add(s, publishers=2)
    assert g.lost == 10


def test_a_second_publisher_seen_as_one_stream_counts_its_offset() -> None:
    # told of one publisher only, the second stream's first number looks like a gap
    g = SequenceGaps()
    g.add(50)
    assert g.add(55) == 4


def test_unknown_sequence_numbers_count_as_received_only() -> None:
    g = SequenceGaps()
    assert g.add(None) == 0 and g.add(0) == 0
    assert (g.received, g.lost) == (2, 0)
