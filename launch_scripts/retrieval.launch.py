"""ROS 2 launch file for users with a ROS 2 Jazzy install:

    ros2 launch launch_scripts/retrieval.launch.py [bin_dir:=<repo>/target/release] [use_sim_time:=true]

Starts every node of the retrieval system as its own process with its
parameters from config/. The nodes are Rust binaries built by cargo (not
ament packages), so they are started by path. With use_sim_time:=true (the
default) the simulator keeps the cell's clock: it publishes /clock and every
other node follows it; set it false when scene_sim is replaced by hardware
drivers."""
import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, TimerAction
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NODES = ["scene_sim", "gus", "image_coordinator", "segmentation", "retrieval_planner", "motion_coordinator"]


def generate_launch_description():
    bin_dir = LaunchConfiguration("bin_dir")
    config_dir = LaunchConfiguration("config_dir")
    actions = [
        DeclareLaunchArgument("bin_dir", default_value=os.path.join(REPO, "target", "release")),
        DeclareLaunchArgument("config_dir", default_value=os.path.join(REPO, "config")),
        DeclareLaunchArgument("use_sim_time", default_value="true"),
    ]
    use_sim_time = LaunchConfiguration("use_sim_time")
    for i, node in enumerate(NODES):
        sim = [] if node == "scene_sim" else ["-p", ["use_sim_time:=", use_sim_time]]
        proc = ExecuteProcess(
            cmd=[PathJoinSubstitution([bin_dir, node]), "--ros-args", "--params-file",
                 PathJoinSubstitution([config_dir, node + ".yaml"]), *sim],
            name=node,
            output="screen",
            additional_env={"RETRIEVAL_CONFIG_DIR": config_dir},
        )
        # RustDDS participants created in the same instant can miss each other
        # in discovery (cause not found yet); start them a little apart.
        actions.append(TimerAction(period=0.3 * i, actions=[proc]))
    return LaunchDescription(actions)
