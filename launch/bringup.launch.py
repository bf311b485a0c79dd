"""Bring up the planner and N simulated arms on a real ROS 2 Jazzy install.

    ros2 launch arm_traj_planner bringup.launch.py sims:=1

The same nodes as ``python -m arm_traj_planner.bringup`` (which is what runs here, where launch
is not available): both are built from arm_traj_planner.bringup_nodes, so names, namespaces,
parameter files and overrides (the planner's sim_namespaces with sims:=N > 1) are the same.
test/test_bringup_nodes.py loads this file with stand-ins for launch and launch_ros and
compares the Node(...) arguments with bringup's command lines.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from arm_traj_planner.bringup_nodes import PACKAGE, bringup_nodes


def _nodes(context, *args, **kwargs):
    config_dir = os.path.join(get_package_share_directory(PACKAGE), "config")
    specs = bringup_nodes(
        sims=int(LaunchConfiguration("sims").perform(context)),
        planner_params=LaunchConfiguration("planner_params").perform(context) or None,
        sim_params=LaunchConfiguration("sim_params").perform(context) or None,
        config_dir=config_dir,
    )
    nodes = []
    for spec in specs:
        parameters = [spec.params_file]
        if spec.overrides:
            parameters.append(spec.override_values())
        nodes.append(
            Node(
                package=PACKAGE,
                executable=spec.executable,
                name=spec.name,
                namespace=spec.namespace,
                parameters=parameters,
                output="screen",
            )
        )
    return nodes


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument("sims", default_value="1", description="simulated arms"),
            DeclareLaunchArgument("planner_params", default_value="", description="planner YAML"),
            DeclareLaunchArgument("sim_params", default_value="", description="sim YAML"),
            OpaqueFunction(function=_nodes),
        ]
    )
