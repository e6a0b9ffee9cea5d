"""Paths of the repository and the built workspace, and a check that it is sourced."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class Workspace:
    repo: Path
    ws: Path
    install: Path
    helpers: Path

    def executable(self, package: str, name: str) -> Path:
        """What `ros2 run package name` starts: install/<package>/lib/<package>/<name>."""
        return self.install / package / "lib" / package / name


WORKSPACE = Workspace(
    REPO, REPO / "ros2_ws", REPO / "ros2_ws" / "install", REPO / "tests" / "helpers"
)


def require_sourced_workspace() -> None:
    """Fail with a clear message when ros2_ws/install/setup.bash is not sourced."""
    install = str(WORKSPACE.install)
    if install not in os.environ.get("COLCON_PREFIX_PATH", "").split(os.pathsep):
        pytest.fail(
            "the workspace is not sourced: run `bash ros2_ws/setup.sh && "
            "source ros2_ws/install/setup.bash` first (or use bash ros2_ws/test.sh)",
            pytrace=False,
        )
