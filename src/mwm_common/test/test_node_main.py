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
