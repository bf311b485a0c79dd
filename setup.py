"""ament_python package arm_traj_planner: the planner core and node, and the simulated arm."""

from glob import glob

from setuptools import find_packages, setup

package_name = "arm_traj_planner"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(
        include=["arm_traj_planner", "arm_traj_planner.*", "sim_bridge", "sim_bridge.*"]
    ),
    package_data={"sim_bridge": ["urdf/*.urdf"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*")),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="arm_traj_planner developers",
    maintainer_email="dev@example.com",
    description="Smooth, time-bounded trajectories for a 4-axis gantry arm (RTPPSO over S-curves).",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "planner_node = arm_traj_planner.planner_node:main",
            "sim_node = sim_bridge.sim_node:main",
            "bringup = arm_traj_planner.bringup:main",
            "demo = arm_traj_planner.demo:main",
        ],
    },
)
