"""The built workspace: environment of install/setup.bash, installed layout, ros2run stand-in."""

from __future__ import annotations

import configparser
import os
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from helpers.workspace import WORKSPACE, require_sourced_workspace

SRC = WORKSPACE.repo / "src"


def _package_xml(pkg_dir: Path) -> ET.Element:
    return ET.parse(pkg_dir / "package.xml").getroot()


def _ament_python_packages() -> list[Path]:
    found = []
    for xml in sorted(SRC.glob("*/package.xml")):
        build_type = _package_xml(xml.parent).findtext("export/build_type")
        if build_type == "ament_python":
            found.append(xml.parent)
    return found


AMENT_PYTHON = _ament_python_packages()


@pytest.fixture(autouse=True)
def _sourced() -> None:
    require_sourced_workspace()


def test_sourced_environment() -> None:
    assert os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST"
    profile = Path(os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"])
    assert profile.is_file()
    python = shutil.which("python")
    assert python is not None
    assert Path(python).parent == WORKSPACE.ws / ".venv" / "bin"
    assert Path(shutil.which("python3") or "").parent == WORKSPACE.ws / ".venv" / "bin"


def test_fastdds_profile_initial_announcements() -> None:
    root = ET.parse(WORKSPACE.ws / "fastdds_profile.xml").getroot()
    ns = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    participant = root.find("f:participant", ns)
    assert participant is not None and participant.get("is_default_profile") == "true"
    ann = participant.find("f:rtps/f:builtin/f:discovery_config/f:initialAnnouncements", ns)
    assert ann is not None
    assert ann.findtext("f:count", namespaces=ns) == "30"
    assert ann.findtext("f:period/f:sec", namespaces=ns) == "0"
    assert ann.findtext("f:period/f:nanosec", namespaces=ns) == "100000000"


def test_setup_bash_alone_gives_the_environment() -> None:
    """A fresh shell with only `source install/setup.bash` can import ROS and the messages."""
    script = (
        "set +u; source ros2_ws/install/setup.bash; set -u; "
        "echo PY=$(command -v python); echo RANGE=$ROS_AUTOMATIC_DISCOVERY_RANGE; "
        "echo PROFILE=$FASTRTPS_DEFAULT_PROFILES_FILE; "
        'python -c "import rclpy, mwm_interfaces.msg, diagnostic_msgs.msg, rosgraph_msgs.msg"'
    )
    env = {"HOME": os.environ.get("HOME", "/root"), "PATH": "/usr/local/bin:/usr/bin:/bin"}
    out = subprocess.run(
        ["bash", "-c", script],
        cwd=WORKSPACE.repo,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    assert f"PY={WORKSPACE.ws}/.venv/bin/python" in out.stdout
    assert "RANGE=LOCALHOST" in out.stdout
    assert f"PROFILE={WORKSPACE.ws}/fastdds_profile.xml" in out.stdout


def test_interfaces_installed() -> None:
    share = WORKSPACE.install / "mwm_interfaces" / "share" / "mwm_interfaces" / "msg"
    for msg in sorted((SRC / "mwm_interfaces" / "msg").glob("*.msg")):
        assert (share / msg.name).is_file(), f"{msg.name} not installed"


@pytest.mark.parametrize("pkg_dir", AMENT_PYTHON, ids=lambda p: p.name)
def test_ament_python_package_installed(pkg_dir: Path) -> None:
    pkg = pkg_dir.name
    assert _package_xml(pkg_dir).findtext("name") == pkg
    cfg = configparser.ConfigParser()
    cfg.read(pkg_dir / "setup.cfg")
    assert cfg.get("develop", "script_dir") == f"$base/lib/{pkg}"
    assert cfg.get("install", "install_scripts") == f"$base/lib/{pkg}"

    prefix = WORKSPACE.install / pkg
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / pkg).is_file()
    assert (prefix / "share" / pkg / "package.xml").is_file()
    for folder, pattern in (("config", "*.yaml"), ("launch", "*"), ("dbc", "*.dbc")):
        for f in sorted((pkg_dir / folder).glob(pattern)):
            if f.is_file() and not f.name.startswith("."):
                assert (prefix / "share" / pkg / folder / f.name).is_file(), f"{f} not installed"

    # console scripts land in lib/<pkg>/ (where `ros2 run` looks); bin/ (on PATH) may only hold
    # the user commands' wrappers, each exec-ing the console script of the same name
    for w in sorted((prefix / "bin").glob("*")):
        assert w.name.startswith("mwm-"), f"{w}: only mwm-* command wrappers belong in bin/"
        assert f"/lib/{pkg}/{w.name}" in w.read_text(), f"{w} does not run lib/{pkg}/{w.name}"
        assert (prefix / "lib" / pkg / w.name).is_file(), f"{w}: no console script {w.name}"
    entry_points = list(prefix.glob("lib/python3*/site-packages/*.egg-info/entry_points.txt"))
    scripts: list[str] = []
    for ep in entry_points:
        parser = configparser.ConfigParser()
        parser.read(ep)
        if parser.has_section("console_scripts"):
            scripts += list(parser["console_scripts"])
    for name in scripts:
        exe = WORKSPACE.executable(pkg, name)
        assert exe.is_file() and os.access(exe, os.X_OK), f"{exe} missing"
    # a node's executable is mwm_common.start:main, which runs its mwm_common.nodes entry
    for ep in entry_points:
        parser = configparser.ConfigParser()
        parser.read(ep)
        if parser.has_section("mwm_common.nodes"):
            for name in parser["mwm_common.nodes"]:
                assert parser.get("console_scripts", name) == "mwm_common.start:main", name


def _ros2run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(WORKSPACE.ws / "ros2run"), *args],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )


def test_ros2run_reports_unknown_executable() -> None:
    out = _ros2run("mwm_plant", "no_such_executable")
    assert out.returncode != 0
    assert "No executable 'no_such_executable'" in out.stderr
    out = _ros2run("no_such_package", "x")
    assert out.returncode != 0
    assert "Package 'no_such_package' not found" in out.stderr


def _setup_cfg(pkg_dir: Path) -> configparser.ConfigParser:
    cfg = configparser.ConfigParser()
    cfg.read(pkg_dir / "setup.cfg")
    return cfg


@pytest.mark.parametrize("pkg_dir", AMENT_PYTHON, ids=lambda p: p.name)
def test_setup_cfg_metadata_is_package_xml(pkg_dir: Path) -> None:
    """setup.cfg's name, version, licence and maintainer are those of package.xml."""
    xml = _package_xml(pkg_dir)
    meta = _setup_cfg(pkg_dir)["metadata"]
    maintainer = xml.find("maintainer")
    assert maintainer is not None
    assert meta["name"] == xml.findtext("name") == pkg_dir.name
    assert meta["version"] == xml.findtext("version")
    assert meta["license"] == xml.findtext("license")
    assert (meta["maintainer"], meta["maintainer_email"]) == (
        maintainer.text,
        maintainer.get("email"),
    )


def test_readme_layout_says_where_the_parameter_files_are() -> None:
    """plant.yaml lives where the README's layout says; the other packages' in config/."""
    readme = (WORKSPACE.repo / "README.md").read_text()
    layout = readme[readme.index("## Layout") :]
    assert "mwm_plant/config/plant.yaml" in layout and "*/config/*.yaml" in layout
    assert (SRC / "mwm_plant" / "mwm_plant" / "config" / "plant.yaml").is_file()
    assert not (SRC / "mwm_plant" / "config").exists()
    installed = WORKSPACE.install / "mwm_plant" / "share" / "mwm_plant" / "config" / "plant.yaml"
    assert installed.is_file()


def test_one_licence_and_its_text() -> None:
    """Every package.xml names the same licence; LICENSE at the root is its text."""
    licences = {_package_xml(x.parent).findtext("license") for x in SRC.glob("*/package.xml")}
    assert licences == {"Apache-2.0"}
    head = " ".join((WORKSPACE.repo / "LICENSE").read_text().split()[:4])
    assert head == "Apache License Version 2.0,"


@pytest.mark.parametrize("pkg_dir", AMENT_PYTHON, ids=lambda p: p.name)
def test_setup_cfg_data_files_installed(pkg_dir: Path) -> None:
    """Each file that a pattern of [options.data_files] matches is installed to its folder,
    and the patterns of the shipped folders match something (config, launch, dbc, ...)."""
    cfg = _setup_cfg(pkg_dir)
    assert cfg.has_section("options.data_files")
    prefix = WORKSPACE.install / pkg_dir.name
    for target, patterns in cfg["options.data_files"].items():
        for pattern in patterns.split():
            files = [f for f in sorted(pkg_dir.glob(pattern)) if f.is_file()]
            folder = Path(pattern).parent
            shipped = [f for f in (pkg_dir / folder).glob("*") if not f.name.startswith(".")]
            assert files or not shipped, f"{pattern} matches none of {shipped}"
            for f in files:
                assert (prefix / target / f.name).is_file(), f"{f} not installed to {target}"
