"""What setup.sh leaves in the venv: the locks it installs and the CMake exports it re-points."""

from __future__ import annotations

import re
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy
import pytest
from helpers.workspace import WORKSPACE

VENV = WORKSPACE.ws / ".venv"
WHEELS = (VENV / ".mwm-mode").is_file() and (VENV / ".mwm-mode").read_text().strip() == "wheels"


@pytest.mark.skipif(not WHEELS, reason="the ros-jazzy-* wheels' exports exist in wheels mode only")
def test_rosidl_exports_name_this_venvs_python_and_numpy() -> None:
    """Every export_*__rosidl_generator_pyExport.cmake names this interpreter's headers and this
    venv's numpy (not the wheel build machine's /opt/python, nor another venv's: uv hard-links
    files from its cache, an edit in place would have leaked into every later venv) and is a
    file of its own (one link)."""
    exports = sorted(VENV.glob("share/*/cmake/export_*__rosidl_generator_pyExport.cmake"))
    assert len(exports) >= 10
    want = f'"{sysconfig.get_paths()["include"]};{numpy.get_include()}"'
    for path in exports:
        found = re.findall(r"INTERFACE_INCLUDE_DIRECTORIES (\"[^\"]*\")", path.read_text())
        assert found == [want], path
        assert path.stat().st_nlink == 1, path


def test_locks_fit_the_requirements() -> None:
    """requirements*.lock.txt were made from the requirements files as they are."""
    res = subprocess.run(
        [sys.executable, str(WORKSPACE.ws / "requirements_lock.py"), "--check"],
        capture_output=True,
        text=True,
        timeout=30,
        check=False,
    )
    assert res.returncode == 0, res.stdout + res.stderr


def test_main_lock_pins_every_top_level_requirement() -> None:
    def pins(path: Path) -> dict[str, str]:
        out = {}
        for line in path.read_text().splitlines():
            if line and not line.startswith("#"):
                name, version = line.split("==")
                out[name.lower().replace("_", "-")] = version
        return out

    lock = pins(WORKSPACE.ws / "requirements.lock.txt")
    dev = pins(WORKSPACE.ws / "requirements-dev.lock.txt")
    assert not set(lock) & set(dev)
    for req, locked in (
        (WORKSPACE.ws / "requirements.txt", lock),
        (WORKSPACE.ws / "requirements-dev.txt", {**lock, **dev}),
    ):
        for name, version in pins(req).items():
            assert locked.get(name) == version, (req.name, name)
