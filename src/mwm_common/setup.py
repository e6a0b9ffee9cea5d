"""setuptools build script of the mwm_common ament_python package (shared core of the nodes)."""

from setuptools import find_packages, setup

package_name = "mwm_common"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
    ],
    package_data={package_name: ["py.typed"]},
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="mwm-hil maintainers",
    maintainer_email="mwm-hil@example.com",
    description="Shared core of the mwm-hil nodes: user errors, the node entry point.",
    license="Apache-2.0",
    extras_require={"test": ["pytest"]},
)
