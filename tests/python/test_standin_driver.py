"""A driver written apart from the simulator moves the hand arm: the
coordinators speak only the standard arm interfaces
(`control_msgs/action/FollowJointTrajectory`, `sensor_msgs/JointState`), so
remapping them to another driver's names is all it takes; the simulator
keeps the scene, the sensors and the hand, and follows that driver's joint
states."""
import json

import pytest

from conftest import reliable

pytestmark = pytest.mark.timeout(600)

SCALE = "4.0"
JOINTS = [f"puma_joint_{i}" for i in range(1, 7)]
DRIVER = "/puma_hand"
ACTION = f"{DRIVER}/joint_trajectory_controller/follow_joint_trajectory"
STATES = f"{DRIVER}/joint_states"


def parked_posture(procs, ros):
    """The hand arm's safe posture, where the real arm is parked when the cell
    starts: read from the simulator's own driver, then that is stopped."""
    from sensor_msgs.msg import JointState

    procs.start("scene_sim", "--ros-args", "-p", "scene_file:=single", name="parking")
    states = []
    sub = ros.node.create_subscription(JointState, "/hand_arm/joint_states", states.append, reliable(10))
    assert ros.spin_until(lambda: states, 60), "no joint states from the simulator's hand arm"
    procs.stop("parking")
    ros.node.destroy_subscription(sub)
    return dict(zip(states[-1].name, states[-1].position))


def test_a_standin_driver_takes_the_hand_arms_place_and_the_retrieval_completes(procs, ros, tmp_path):
    from rclpy.action import ActionClient
    from retrieval_msgs.action import RetrieveObjects
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    home = parked_posture(procs, ros)
    initial = [home[f"hand_joint{i}"] for i in range(1, 7)]
    joints = "[" + ", ".join(JOINTS) + "]"
    # The simulator (its clock, which the driver follows), then the driver,
    # then the rest, each seen before the next starts, as a cell comes up.
    # (Started all in the same instant, the test failed 2 of 2 times after
    # other test files in one session, cause not found; alone it passed.)
    # The geometric world: in the physical one the held object slipped out in
    # transport in about 1 of 10 runs with this driver (see the README's known
    # limitations), a flake this test is not about.
    procs.start("scene_sim", "--ros-args", "-p", "scene_file:=single", "-p", f"time_scale:={SCALE}",
                "-p", "physics.enabled:=false", "-p", "external_hand_arm:=true", "-p", f"hand_joints:={joints}",
                "-r", f"hand_arm/joint_states:={STATES}", "-p", f"truth_file:={tmp_path / 'truth.json'}")
    logs = []
    ros.node.create_subscription(String, "/scene_sim/truth_log", lambda m: logs.append(json.loads(m.data)),
                                 reliable(1, transient=True))
    assert ros.spin_until(lambda: logs, 60), "no truth log from the simulator"
    procs.start_python("standin_arm_driver.py", "--ros-args", "-r", f"__ns:={DRIVER}",
                       "-p", "use_sim_time:=true", "-p", f"joints:={joints}",
                       "-p", "initial_positions:=[" + ", ".join(repr(q) for q in initial) + "]")
    driven = []
    ros.node.create_subscription(JointState, STATES, driven.append, reliable(10))
    assert ros.spin_until(lambda: driven, 60), "the stand-in driver publishes no joint states"
    procs.start("gus")
    procs.start("image_coordinator", "--ros-args", "-p", f"time_scale:={SCALE}")
    procs.start("segmentation")
    procs.start("retrieval_planner")
    procs.start("motion_coordinator", "--ros-args", "-p", f"time_scale:={SCALE}", "-p", f"hand_joints:={joints}",
                "-r", f"hand_arm/follow_joint_trajectory:={ACTION}", "-r", f"hand_arm/joint_states:={STATES}")
    client = ActionClient(ros.node, RetrieveObjects, "/retrieve_objects")
    assert ros.spin_until(client.server_is_ready, 60)
    handle = ros.wait_future(client.send_goal_async(RetrieveObjects.Goal(max_attempts=4)), 30)
    assert handle.accepted
    r = ros.wait_future(handle.get_result_async(), 500).result
    truth = (tmp_path / "truth.json").read_text() if (tmp_path / "truth.json").exists() else ""
    assert r.success and r.objects_removed == 1, (r, procs.log("motion_coordinator")[-3000:], truth)
    assert r.anomalies == 0, r
    ros.spin_until(lambda: logs and logs[-1]["removed"] == [1], 10)
    assert logs[-1]["removed"] == [1] and logs[-1]["collisions"] == [], logs[-1]
    # The stand-in moved the arm (its joint states changed), and the
    # simulator served no hand-arm trajectory of its own.
    assert driven and list(driven[0].name) == JOINTS
    travel = max(max(abs(a - b) for a, b in zip(s.position, initial)) for s in driven)
    assert travel > 0.1, travel
    from rclpy.action import get_action_names_and_types

    actions = {n for n, _ in get_action_names_and_types(ros.node)}
    assert ACTION in actions and "/hand_arm/follow_joint_trajectory" not in actions, actions
    assert "/scanner_arm/follow_joint_trajectory" in actions
