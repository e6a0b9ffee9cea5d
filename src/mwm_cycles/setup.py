"""setuptools build script of the mwm_cycles ament_python package.

Built by colcon (`bash ros2_ws/setup.sh`, or `colcon build` under a stock ROS 2 Jazzy).
"""

import os
from glob import glob

from setuptools import find_packages, setup

package_name = "mwm_cycles"

# Executables started by `ros2 run mwm_cycles <executable>` (here: `ros2_ws/ros2run`),
# installed to lib/mwm_cycles/<executable>.
console_scripts: list[str] = [
    "driver_node = mwm_cycles.driver_node:main",
    "mwm-sim = mwm_cycles.cycles.cli:main",
]


def package_files(pattern: str) -> list[str]:
    """Files matching ``pattern`` (relative to this folder), without hidden files like .gitkeep."""
    return sorted(f for f in glob(pattern) if os.path.isfile(f))


data_files = [
    ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
    (f"share/{package_name}", ["package.xml", "README.md"]),
    # mwm-sim on PATH once the workspace is sourced (colcon puts install/<pkg>/bin on PATH)
    ("bin", package_files("bin/*")),
    (f"share/{package_name}/scenarios", package_files("scenarios/*.yaml")),
]

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    # an empty glob installs nothing
    data_files=[(target, files) for target, files in data_files if files],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="mwm-hil maintainers",
    maintainer_email="mwm-hil@example.com",
    description="Working-cycle tooling (scenarios, operator model, mwm-sim) for mwm-hil.",
    license="Apache-2.0",
    extras_require={"test": ["pytest"]},
    entry_points={"console_scripts": console_scripts},
)
