"""Bring up the planner and N simulated arms on a real ROS 2 Jazzy install.

    ros2 launch arm_traj_planner bringup.launch.py sims:=1

The same as ``python -m arm_traj_planner.bringup`` (which is what runs here, where launch is
not available): the planner with config/planner.yaml, sim_0 in the root namespace and
sim_1 ... sim_{N-1} in their own namespaces, with config/sim.yaml.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _nodes(context, *args, **kwargs):
    share = get_package_share_directory("arm_traj_planner")
    planner_params = LaunchConfiguration("planner_params").perform(context) or os.path.join(
        share, "config", "planner.yaml"
    )
    sim_params = LaunchConfiguration("sim_params").perform(context) or os.path.join(
        share, "config", "sim.yaml"
    )
    sims = int(LaunchConfiguration("sims").perform(context))
    nodes = [
        Node(
            package="arm_traj_planner",
            executable="planner_node",
            name="planner",
            parameters=[planner_params],
            output="screen",
        )
    ]
    for index in range(sims):
        nodes.append(
            Node(
                package="arm_traj_planner",
                executable="sim_node",
                name="sim",
                namespace=f"sim_{index}" if index else "",
                parameters=[sim_params],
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
