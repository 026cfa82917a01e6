"""ament_python package prpd_bringup: launch files and parameter sets (colcon with setuptools < 80)."""

from glob import glob

from setuptools import setup

package_name = "prpd_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=[package_name],
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="PRPD project",
    maintainer_email="prpd@example.com",
    description="PRPD bringup: launch files for the sim and rig node sets.",
    license="Apache-2.0",
)
