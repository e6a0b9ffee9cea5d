"""mwm_common.node_main: parameter files checked before rclpy.init, one line each."""

from pathlib import Path

import pytest

node_main = pytest.importorskip("mwm_common.node_main")


def test_params_file_errors_name_file_and_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    a: [1\n")
    msg = node_main.params_file_errors(["x", "--ros-args", "--params-file", str(bad)])
    assert msg is not None and msg.startswith(f"Couldn't parse params file {bad}: line 3: ")
    assert "not valid YAML" in msg and "\n" not in msg


def test_params_file_errors_missing_and_not_a_mapping(tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    assert node_main.params_file_errors(["--params-file", str(missing)]) == (
        f"Couldn't parse params file {missing}: No such file or directory"
    )
    lst = tmp_path / "list.yaml"
    lst.write_text("- 1\n- 2\n")
    assert "must be a mapping" in node_main.params_file_errors(["--params-file", str(lst)])


def test_params_file_errors_none_for_good_files(tmp_path: Path) -> None:
    good = tmp_path / "good.yaml"
    good.write_text("plant_node:\n  ros__parameters:\n    rate_hz: 100.0\n")
    assert node_main.params_file_errors(["--ros-args", "--params-file", str(good)]) is None
    assert node_main.params_file_errors(["x"]) is None


def test_counting_with_and_without_message_info() -> None:
    """Two-argument callbacks book the sequence numbers (a gap is a loss); for an executor
    without message info (set_message_info(False)) one-argument ones count arrivals only."""
    import inspect

    from mwm_common.counters import SequenceGaps
    from mwm_common.node_main import counting, set_message_info

    got: list[str] = []
    gaps = SequenceGaps()
    cb = counting(gaps, got.append)
    assert len(inspect.signature(cb).parameters) == 2  # rclpy then passes the message info
    for seq in (1, 2, 5):  # 3 and 4 lost on the way
        cb(f"m{seq}", {"publication_sequence_number": seq})
    assert (got, gaps.received, gaps.lost) == (["m1", "m2", "m5"], 3, 2)
    set_message_info(False)
    try:
        plain = SequenceGaps()
        cb1 = counting(plain, got.append)
        assert len(inspect.signature(cb1).parameters) == 1
        cb1("x")
        cb1("y")
        assert (got[-2:], plain.received, plain.lost) == (["x", "y"], 2, 0)
    finally:
        set_message_info(True)
    assert len(inspect.signature(counting(gaps, got.append)).parameters) == 2
