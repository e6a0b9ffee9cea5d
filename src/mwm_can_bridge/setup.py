"""setuptools build script of the mwm_can_bridge ament_python package.

Built by colcon (`bash ros2_ws/setup.sh`, or `colcon build` under a stock ROS 2 Jazzy).
"""

import os
from glob import glob

from setuptools import find_packages, setup

package_name = "mwm_can_bridge"

# Executables started by `ros2 run mwm_can_bridge <executable>` (here: `ros2_ws/ros2run`),
# installed to lib/mwm_can_bridge/<executable>.
# Add one line per executable:
#     "<executable> = <python module>:<function>",
console_scripts: list[str] = [
    "can_bridge_node = mwm_can_bridge.can_bridge_node:main",
]


def package_files(pattern: str) -> list[str]:
    """Files matching ``pattern`` (relative to this folder), without hidden files like .gitkeep."""
    return sorted(f for f in glob(pattern) if os.path.isfile(f))


data_files = [
    ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
    (f"share/{package_name}", ["package.xml"]),
    (f"share/{package_name}/config", package_files("config/*.yaml")),
    (f"share/{package_name}/dbc", package_files("dbc/*.dbc")),
    (f"share/{package_name}/examples", package_files("examples/*.py")),
    (f"share/{package_name}/benchmarks", package_files("benchmarks/*.py")),
]

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    # an empty glob installs nothing
    data_files=[(target, files) for target, files in data_files if files],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="mwm-hil maintainers",
    maintainer_email="mwm-hil@example.com",
    description="J1939 CAN bridge of the mwm-hil emulator.",
    license="Apache-2.0",
    extras_require={"test": ["pytest"]},
    entry_points={"console_scripts": console_scripts},
)
