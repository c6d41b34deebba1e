"""The simulator's arms as a ROS 2 arm driver presents them, driven from
rclpy: `control_msgs/action/FollowJointTrajectory` on
`<arm>/follow_joint_trajectory`, `sensor_msgs/JointState` on
`<arm>/joint_states`, the cell's URDF on `/robot_description`, and the
transforms on `/tf` and `/tf_static` that robot_state_publisher computes
from them."""
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from conftest import reliable

pytestmark = pytest.mark.timeout(240)

# The PUMA 560's joint limits (degrees), as its kinematics declares them.
LIMITS_DEG = [(-160, 160), (-45, 225), (-225, 45), (-110, 170), (-100, 100), (-266, 266)]


def rot(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    x, y, z = axis
    c, s, C = math.cos(angle), math.sin(angle), 1 - math.cos(angle)
    return np.array([[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                     [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                     [z * x * C - y * s, z * y * C + x * s, c + z * z * C]])


def origin_matrix(el):
    t = np.eye(4)
    o = el.find("origin")
    if o is None:
        return t
    xyz = [float(v) for v in o.get("xyz", "0 0 0").split()]
    r, p, y = [float(v) for v in o.get("rpy", "0 0 0").split()]
    t[:3, :3] = rot([0, 0, 1], y) @ rot([0, 1, 0], p) @ rot([1, 0, 0], r)
    t[:3, 3] = xyz
    return t


def urdf_pose(urdf, frame, positions):
    """World pose of `frame` from the URDF and joint positions (by name), the
    way robot_state_publisher chains them."""
    joints = {j.find("child").get("link"): j for j in urdf.findall("joint")}
    pose = np.eye(4)
    while frame in joints:
        j = joints[frame]
        t = origin_matrix(j)
        if j.get("type") == "revolute":
            axis = [float(v) for v in j.find("axis").get("xyz").split()]
            turn = np.eye(4)
            turn[:3, :3] = rot(axis, positions[j.get("name")])
            t = t @ turn
        pose = t @ pose
        frame = j.find("parent").get("link")
    return pose


def tf_matrix(tr):
    q = tr.rotation
    x, y, z, w = q.x, q.y, q.z, q.w
    m = np.eye(4)
    m[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    m[:3, 3] = [tr.translation.x, tr.translation.y, tr.translation.z]
    return m


def tf_pose(edges, frame):
    pose = np.eye(4)
    while frame in edges:
        parent, m = edges[frame]
        pose = m @ pose
        frame = parent
    return pose


class Arms:
    def __init__(self, ros):
        from rclpy.action import ActionClient
        from control_msgs.action import FollowJointTrajectory
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String
        from tf2_msgs.msg import TFMessage

        self.ros = ros
        self.states = {"scanner": [], "hand": []}
        self.clients = {}
        for arm in self.states:
            ros.node.create_subscription(JointState, f"/{arm}_arm/joint_states",
                                         self.states[arm].append, reliable(10))
            self.clients[arm] = ActionClient(ros.node, FollowJointTrajectory, f"/{arm}_arm/follow_joint_trajectory")
        self.description = []
        ros.node.create_subscription(String, "/robot_description", self.description.append, reliable(1, transient=True))
        self.static = []
        ros.node.create_subscription(TFMessage, "/tf_static", self.static.append, reliable(1, transient=True))
        self.tf = []
        ros.node.create_subscription(TFMessage, "/tf", self.tf.append, reliable(10))
        for c in self.clients.values():
            assert ros.spin_until(c.server_is_ready, 60), "no follow_joint_trajectory server"
        assert ros.spin_until(lambda: all(self.states.values()) and self.description and self.static, 30)

    def joints(self, arm):
        s = self.states[arm][-1]
        return dict(zip(s.name, s.position))

    def follow(self, arm, names, points, feedback=None):
        """Sends a trajectory (points: (t, positions by `names` order,
        velocities or None)); returns (status, result)."""
        from builtin_interfaces.msg import Duration
        from control_msgs.action import FollowJointTrajectory
        from trajectory_msgs.msg import JointTrajectoryPoint

        goal = FollowJointTrajectory.Goal()
        goal.trajectory.joint_names = list(names)
        for t, q, v in points:
            p = JointTrajectoryPoint(positions=[float(x) for x in q])
            if v is not None:
                p.velocities = [float(x) for x in v]
            p.time_from_start = Duration(sec=int(t), nanosec=int(round((t % 1) * 1e9)))
            goal.trajectory.points.append(p)
        cb = (lambda f: feedback.append(f.feedback)) if feedback is not None else None
        handle = self.ros.wait_future(self.clients[arm].send_goal_async(goal, feedback_callback=cb), 30)
        assert handle.accepted
        r = self.ros.wait_future(handle.get_result_async(), 120)
        return r.status, r.result


def test_each_arm_follows_a_joint_trajectory_and_its_frames_are_the_urdfs(procs, ros):
    from action_msgs.msg import GoalStatus
    from control_msgs.action import FollowJointTrajectory

    procs.start("scene_sim", "--ros-args", "-p", "scene_file:=single", "-p", "time_scale:=10.0")
    arms = Arms(ros)
    urdf = ET.fromstring(arms.description[-1].data)
    # Each arm's six revolute joints, with the PUMA's limits.
    revolute = {j.get("name"): j for j in urdf.findall("joint") if j.get("type") == "revolute"}
    for arm in ("scanner", "hand"):
        names = [f"{arm}_joint{i}" for i in range(1, 7)]
        assert sorted(arms.joints(arm)) == sorted(names)
        for name, (lo, hi) in zip(names, LIMITS_DEG):
            limit = revolute[name].find("limit")
            assert float(limit.get("lower")) == pytest.approx(math.radians(lo))
            assert float(limit.get("upper")) == pytest.approx(math.radians(hi))
    assert len(revolute) == 12

    # The hand arm through two points, its joints named in another order;
    # the middle point with velocities (a spline), the last at rest.
    start = arms.joints("hand")
    names = [f"hand_joint{i}" for i in (3, 1, 2, 6, 5, 4)]
    delta = {"hand_joint1": 0.3, "hand_joint2": -0.15, "hand_joint3": 0.2,
             "hand_joint4": 0.25, "hand_joint5": -0.2, "hand_joint6": 0.5}
    mid = [start[n] + delta[n] / 2 for n in names]
    end = [start[n] + delta[n] for n in names]
    feedback = []
    status, result = arms.follow("hand", names, [(1.0, mid, [delta[n] / 2 for n in names]), (2.0, end, None)], feedback)
    assert status == GoalStatus.STATUS_SUCCEEDED and result.error_code == 0, result.error_string
    assert feedback and all(list(f.joint_names) == [f"hand_joint{i}" for i in range(1, 7)] for f in feedback)
    assert all(max(abs(e) for e in f.error.positions) == 0.0 for f in feedback)
    # The last feedback is the last point.
    last = dict(zip(feedback[-1].joint_names, feedback[-1].desired.positions))
    assert all(last[n] == pytest.approx(q, abs=1e-9) for n, q in zip(names, end))
    n_before = len(arms.states["hand"])
    assert ros.spin_until(lambda: len(arms.states["hand"]) > n_before + 1, 10)
    now = arms.joints("hand")
    assert all(now[n] == pytest.approx(q, abs=1e-9) for n, q in zip(names, end))

    # /tf and /tf_static give the frames the URDF gives at these joint
    # positions (what robot_state_publisher would compute).
    n_tf = len(arms.tf)
    assert ros.spin_until(lambda: len(arms.tf) > n_tf + 1, 10)
    edges = {}
    for msg in [*arms.static, arms.tf[-1]]:
        for t in msg.transforms:
            edges[t.child_frame_id] = (t.header.frame_id, tf_matrix(t.transform))
    positions = {**arms.joints("scanner"), **arms.joints("hand")}
    for frame in ("hand_tool", "hand_link3", "scanner_head", "scanner_tool"):
        want = urdf_pose(urdf, frame, positions)
        got = tf_pose(edges, frame)
        assert np.allclose(got, want, atol=1e-9), frame
    # The hand arm left its safe position: the interlock keeps the scanner arm in.
    s = arms.joints("scanner")
    status, result = arms.follow("scanner", list(s), [(1.0, [q + 0.1 for q in s.values()], None)])
    assert result.error_code == FollowJointTrajectory.Result.INVALID_GOAL and "interlock" in result.error_string
    assert arms.joints("scanner") == pytest.approx(s)
    # Back to the safe position; then the scanner arm may move.
    status, result = arms.follow("hand", list(start), [(1.5, list(start.values()), None)])
    assert result.error_code == 0, result.error_string
    status, result = arms.follow("scanner", list(s), [(1.0, [q + 0.05 for q in s.values()], None)])
    assert result.error_code == 0, result.error_string


def test_bad_trajectories_are_refused_with_the_controllers_error_codes(procs, ros):
    from action_msgs.msg import GoalStatus
    from control_msgs.action import FollowJointTrajectory

    procs.start("scene_sim", "--ros-args", "-p", "scene_file:=single", "-p", "time_scale:=10.0")
    arms = Arms(ros)
    start = arms.joints("hand")
    names = list(start)
    q = list(start.values())
    R = FollowJointTrajectory.Result
    cases = [
        ([*names[:5], "elbow"], [(1.0, q, None)], R.INVALID_JOINTS, "elbow"),
        (names[:5], [(1.0, q[:5], None)], R.INVALID_JOINTS, names[5]),
        (names, [(1.0, [*q[:4], 3.0, q[5]], None)], R.INVALID_GOAL, f"{names[4]} = 3.0000 rad is outside"),
        (names, [(1.0, q, None), (1.0, q, None)], R.INVALID_GOAL, "time_from_start"),
        (names, [(1.0, [*q[:2], math.nan, *q[3:]], None)], R.INVALID_GOAL, "not finite"),
        (names, [(1.0, q[:5] + [q[5]], [0.0] * 4)], R.INVALID_GOAL, "4 velocities for 6 joints"),
        (names, [], R.INVALID_GOAL, "no points"),
    ]
    for joint_names, points, code, words in cases:
        status, result = arms.follow("hand", joint_names, points)
        assert status == GoalStatus.STATUS_ABORTED, (joint_names, points)
        assert result.error_code == code and words in result.error_string, result.error_string
        assert arms.joints("hand") == pytest.approx(start), "a refused goal moved the arm"
    # The driver keeps serving: a good goal is followed.
    status, result = arms.follow("hand", names, [(0.5, [x + 0.05 for x in q], None)])
    assert status == GoalStatus.STATUS_SUCCEEDED and result.error_code == 0


def test_the_hand_and_the_fault_service_refuse_malformed_requests_with_reasons_and_keep_serving(procs, ros):
    """`hand/command` and `~/inject_fault` (the simulator's services) given
    NaN, infinities, out-of-range sizes, unknown commands, kinds and ids:
    each refused with its reason, nothing changed, and the next good request
    served."""
    from retrieval_msgs.srv import HandCommand, InjectFault

    procs.start("scene_sim", "--ros-args", "-p", "scene_file:=single", "-p", "time_scale:=10.0")
    hand = ros.node.create_client(HandCommand, "/hand/command")
    fault = ros.node.create_client(InjectFault, "/scene_sim/inject_fault")
    H, F = HandCommand.Request, InjectFault.Request
    for req, why in [
        (H(command=H.PRESHAPE, aperture=math.nan), "aperture NaN outside"),
        (H(command=H.PRESHAPE, aperture=math.inf), "aperture inf outside"),
        (H(command=H.PRESHAPE, aperture=-0.01), "outside"),
        (H(command=H.PRESHAPE, aperture=5.0), "outside"),
        (H(command=9), "9"),
    ]:
        r = ros.call(hand, req)
        assert not r.success and why in r.message, (req, r.message)
    assert ros.call(hand, H(command=H.PRESHAPE, aperture=0.06)).success
    assert ros.call(hand, H(command=H.OPEN)).success

    def pose(req, x=0.1, y=0.1, w=1.0):
        req.pose.position.x, req.pose.position.y, req.pose.orientation.w = x, y, w
        return req

    for req, why in [
        (pose(F(kind=F.MOVE_OBJECT, object_id=1), x=math.nan), "pose is not finite"),
        (pose(F(kind=F.MOVE_OBJECT, object_id=1), w=math.inf), "pose is not finite"),
        (pose(F(kind=F.MOVE_OBJECT, object_id=77)), "no object 77"),
        (pose(F(kind=F.ADD_OBJECT, a1=-0.02, a2=0.02, a3=0.02, e1=1.0, e2=1.0)), "sizes must be positive"),
        (pose(F(kind=F.ADD_OBJECT, a1=0.02, a2=math.nan, a3=0.02, e1=1.0, e2=1.0)), "sizes must be positive"),
        (pose(F(kind=F.ADD_OBJECT, a1=0.02, a2=0.02, a3=0.02, e1=0.0, e2=9.0)), "e1 and e2 in [0.05, 2]"),
        (F(kind=F.REMOVE_OBJECT, object_id=77), "no object 77"),
        (F(kind=F.TACTILE_NOISE, value=-1.0), "must be a finite number >= 0"),
        (F(kind=F.TACTILE_NOISE, value=math.nan), "must be a finite number >= 0"),
        (F(kind=42), "unknown fault kind 42"),
    ]:
        r = ros.call(fault, req)
        assert not r.success and why in r.message, (req, r.message)
    # Nothing changed; good requests are served.
    r = ros.call(fault, pose(F(kind=F.MOVE_OBJECT, object_id=1), x=0.02, y=0.01))
    assert r.success and "object 1 moved" in r.message, r.message
    assert ros.call(fault, F(kind=F.TACTILE_NOISE, value=0.0)).success
    assert procs.procs["scene_sim"][0].poll() is None
