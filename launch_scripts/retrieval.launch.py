"""ROS 2 launch file for users with a ROS 2 Jazzy install:

    ros2 launch launch_scripts/retrieval.launch.py [bin_dir:=<repo>/target/release]
        [config_dir:=<repo>/config] [namespace:=cell1] [use_sim_time:=true]
        [params_file:=my_overrides.yaml] [scene_file:=config/scenes/cluster.yaml]

Starts every node of the retrieval system as a launch_ros ``Node``: its own
process, named, in the launch's namespace, with its parameters from
config/<node>.yaml (then ``params_file`` if given, which may hold ``/**`` or
per-node sections), and remappable like any ROS 2 node (``ros2 launch`` on
the command line, or include this file in your own and set ``remappings``).
The nodes are Rust binaries built by cargo, not ament packages, so each is
found by path in ``bin_dir``; a missing one stops the launch with one error
naming it and the build command, and the launch exits with a failure.
With use_sim_time:=true (the default) the simulator keeps the cell's clock:
it publishes /clock and every other node follows it; set it false when
scene_sim is replaced by hardware drivers."""
import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NODES = ["scene_sim", "gus", "image_coordinator", "segmentation", "retrieval_planner", "motion_coordinator"]


def _exited(event, context):
    if event.returncode != 0 and not context.is_shutdown:
        raise RuntimeError(f"{event.action.name} exited with code {event.returncode}: "
                           "the cell does not run without it (its log above says why)")
    return [EmitEvent(event=Shutdown(reason=f"{event.action.name} exited"))]


def _nodes(context):
    value = lambda name: LaunchConfiguration(name).perform(context)  # noqa: E731
    bin_dir, config_dir = value("bin_dir"), value("config_dir")
    missing = [n for n in NODES if not os.access(os.path.join(bin_dir, n), os.X_OK)]
    if missing:
        raise RuntimeError(
            f"not built in bin_dir {bin_dir}: {', '.join(missing)} "
            f"(build them with `cargo build --workspace --release` in {REPO}, or pass bin_dir:=...)")
    sim_time = value("use_sim_time").lower() in ("true", "1", "yes")
    extra = value("params_file")
    scene = value("scene_file")
    actions = []
    for name in NODES:
        params = [os.path.join(config_dir, name + ".yaml")]
        if extra:
            params.append(extra)
        if name == "scene_sim":
            if scene:
                params.append({"scene_file": scene})
        else:
            params.append({"use_sim_time": sim_time})
        node = Node(
            executable=os.path.join(bin_dir, name),
            name=name,
            namespace=value("namespace"),
            parameters=params,
            output="screen",
            additional_env={"RETRIEVAL_CONFIG_DIR": config_dir},
        )
        # A node that exits on its own stops the launch, so a broken cell does
        # not half run; one that failed (it could not start, or crashed) makes
        # the launch fail too (exit code 1).
        actions.append(RegisterEventHandler(OnProcessExit(target_action=node, on_exit=_exited)))
        actions.append(node)
    return actions


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("bin_dir", default_value=os.path.join(REPO, "target", "release"),
                              description="folder of the built node binaries (cargo build --workspace --release)"),
        DeclareLaunchArgument("config_dir", default_value=os.path.join(REPO, "config"),
                              description="folder of the nodes' parameter files (<node>.yaml) and scenes"),
        DeclareLaunchArgument("namespace", default_value="",
                              description="namespace of every node (and of their relative topics and services)"),
        DeclareLaunchArgument("use_sim_time", default_value="true",
                              description="every node but scene_sim follows the simulator's /clock"),
        DeclareLaunchArgument("params_file", default_value="",
                              description="a ros__parameters YAML applied after config/<node>.yaml (/** or per node)"),
        DeclareLaunchArgument("scene_file", default_value="",
                              description="scene for the simulator (default: scene_sim.yaml's scene_file)"),
        OpaqueFunction(function=_nodes),
    ])
