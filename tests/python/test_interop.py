"""rclpy (Fast DDS) against the Rust nodes: every message type both ways,
services and actions both ways, graph introspection, parameters, a large
image, malformed input and clean shutdown. Each test has its own ROS domain;
every process it starts is stopped at its end."""
import json
import math
import signal
import subprocess

import pytest

from conftest import BIN_DIR, NODES, diagnostics_of, reliable
from msg_samples import diff, message_class, sample

pytestmark = pytest.mark.timeout(120)


def package_message_names():
    import retrieval_msgs.msg as m

    return sorted(n for n in dir(m) if not n.startswith("_") and hasattr(getattr(m, n), "get_fields_and_field_types"))


def test_rust_mirrors_match_rosidl_for_every_type():
    """No drift in field name, type or order between the Rust mirror (ours
    and the standard types) and the interface files as rosidl built them."""
    out = subprocess.run([str(BIN_DIR / "retrieval_msgs_schema")], check=True, capture_output=True, text=True)
    schemas = json.loads(out.stdout)
    mirrored_msgs = {k.split("/")[2] for k in schemas if k.startswith("retrieval_msgs/msg/")}
    assert mirrored_msgs == set(package_message_names())
    assert len(schemas) > 40
    for full_name, fields in schemas.items():
        pkg, _kind, name = full_name.split("/")
        cls = message_class(f"{pkg}/{name}") if pkg != "tf2_msgs" else None
        if cls is None:  # no tf2_msgs wheel on PyPI; checked by its one field
            assert fields == [["transforms", "sequence<geometry_msgs/TransformStamped>"]]
            continue
        want = [list(f) for f in cls.get_fields_and_field_types().items()]
        assert fields == want, f"{full_name}: Rust {fields} != rosidl {want}"


def test_every_message_from_rust_arrives_in_rclpy_with_every_field(procs, ros):
    procs.start("interop_probe")
    names = package_message_names()
    got = {}
    for name in names:
        cls = message_class(f"retrieval_msgs/{name}")
        ros.node.create_subscription(cls, f"/probe/out/{name}", lambda m, n=name: got.setdefault(n, m), reliable(1, transient=True))
    assert ros.spin_until(lambda: len(got) == len(names), 30), f"missing: {set(names) - set(got)}"
    for name in names:
        want = sample(message_class(f"retrieval_msgs/{name}"), 1)
        assert diff(got[name], want, name) == []


def test_every_message_from_rclpy_is_decoded_by_rust_with_every_field(procs, ros):
    from std_msgs.msg import String

    procs.start("interop_probe")
    names = package_message_names()
    verdicts = []
    ros.node.create_subscription(String, "/probe/verdicts", lambda m: verdicts.append(m.data), reliable(100))
    pubs = {n: ros.node.create_publisher(message_class(f"retrieval_msgs/{n}"), f"/probe/in/{n}", reliable()) for n in names}
    msgs = {n: sample(message_class(f"retrieval_msgs/{n}"), 2) for n in names}

    def all_ok():
        ok = {v.split()[1] for v in verdicts if v.endswith(" ok")}
        for n in names:
            if n not in ok:
                pubs[n].publish(msgs[n])
        return ok >= set(names)

    assert ros.spin_until(all_ok, 40, step=0.2), f"verdicts: {verdicts}"
    assert not [v for v in verdicts if "MISMATCH" in v]


def test_service_served_by_rust_called_from_rclpy(procs, ros):
    from retrieval_msgs.msg import GraspPlan, SceneObject
    from retrieval_msgs.srv import PlanGrasp

    procs.start("interop_probe")
    client = ros.node.create_client(PlanGrasp, "/probe/plan_grasp")
    req = PlanGrasp.Request()
    req.scene.objects = [SceneObject(id=4), SceneObject(id=9), SceneObject(id=11)]
    resp = ros.call(client, req, timeout=30)
    assert resp.success
    assert resp.message == "objects: 4,9,11"
    assert diff(resp.plan, sample(GraspPlan, 13), "plan") == []


def send_goal(ros, client, goal, feedback=None):
    handle = ros.wait_future(client.send_goal_async(goal, feedback_callback=feedback), 20)
    return handle


def test_action_served_by_rust_accepts_feeds_back_succeeds_rejects_and_cancels(procs, ros):
    from rclpy.action import ActionClient
    from action_msgs.msg import GoalStatus
    from retrieval_msgs.action import ScanRegion

    procs.start("interop_probe")
    client = ActionClient(ros.node, ScanRegion, "/probe/scan_region")
    assert ros.spin_until(lambda: client.server_is_ready(), 30)

    feedback = []
    goal = ScanRegion.Goal(length_x=0.4, length_y=0.3, rows=4, cols=6)
    handle = send_goal(ros, client, goal, lambda fb: feedback.append(fb.feedback))
    assert handle.accepted
    result = ros.wait_future(handle.get_result_async(), 20)
    assert result.status == GoalStatus.STATUS_SUCCEEDED
    assert result.result.success and result.result.subscans_completed == 4 and result.result.set_id == 6
    ros.spin_for(0.3)
    assert [f.subscans_done for f in feedback] == [1, 2, 3, 4]
    assert feedback[-1].stage == "scanning 4/4" and feedback[-1].progress == pytest.approx(1.0)

    bad = ScanRegion.Goal(length_x=-1.0, length_y=0.3, rows=2)
    assert not send_goal(ros, client, bad).accepted
    nan = ScanRegion.Goal(length_x=0.2, length_y=0.3, rows=2)
    nan.world_from_region.position.x = math.nan
    assert not send_goal(ros, client, nan).accepted

    long_goal = ScanRegion.Goal(length_x=0.4, length_y=0.3, rows=50)
    handle = send_goal(ros, client, long_goal)
    assert handle.accepted
    ros.spin_for(0.5)
    cancel = ros.wait_future(handle.cancel_goal_async(), 20)
    assert len(cancel.goals_canceling) == 1
    result = ros.wait_future(handle.get_result_async(), 20)
    assert result.status == GoalStatus.STATUS_CANCELED
    assert not result.result.success and result.result.subscans_completed < 50


def test_service_and_action_served_by_rclpy_called_from_rust(procs, ros):
    from rclpy.action import ActionServer
    from std_msgs.msg import String
    from retrieval_msgs.action import ScanRegion
    from retrieval_msgs.srv import PlanGrasp

    requests = []

    def plan_grasp(req, resp):
        requests.append(req)
        return sample(PlanGrasp.Response, 4)

    ros.node.create_service(PlanGrasp, "/py/plan_grasp", plan_grasp)

    def execute(goal_handle):
        for i in range(goal_handle.request.rows):
            goal_handle.publish_feedback(ScanRegion.Feedback(subscans_done=i + 1, subscans_total=goal_handle.request.rows))
        goal_handle.succeed()
        return ScanRegion.Result(success=True, subscans_completed=goal_handle.request.rows, set_id=goal_handle.request.cols)

    ActionServer(ros.node, ScanRegion, "/py/scan_region", execute)
    verdicts = []
    ros.node.create_subscription(String, "/probe/verdicts", lambda m: verdicts.append(m.data), reliable(100))
    procs.start("interop_probe")
    cmd = ros.node.create_publisher(String, "/probe/commands", reliable())

    def done():
        cmd.publish(String(data="client"))
        return sum(v.startswith("client ") for v in verdicts) >= 2

    assert ros.spin_until(done, 90, step=0.3), verdicts
    assert "client service ok" in verdicts, verdicts
    assert any(v.startswith("client action ok") for v in verdicts), verdicts
    assert diff(requests[0], sample(PlanGrasp.Request, 3), "request") == []


def test_rclpy_lists_nodes_topics_and_parameters_and_sets_one(procs, ros):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters

    procs.start_nodes(NODES)
    assert ros.spin_until(lambda: set(NODES) <= ros.node_names(), 30), ros.node_names()
    topics = dict(ros.node.get_topic_names_and_types())
    assert topics.get("/subscan_sets") == ["retrieval_msgs/msg/SubscanSet"]
    assert topics.get("/diagnostics") == ["diagnostic_msgs/msg/DiagnosticArray"]
    assert "rcl_interfaces/msg/Log" in topics.get("/rosout", [])

    expected = {
        "segmentation": {"height_threshold", "min_region_area", "erosion_radius", "max_pixels"},
        "retrieval_planner": {"d_t", "d_a", "rho_min", "lateral_height", "alpha_min", "l_min", "strata_gap"},
        "gus": {"camera_rate_hz", "projection_correction", "min_peak", "scanner.standoff", "scanner.columns"},
        "image_coordinator": {"imaging_length", "coverage_height", "default_velocity", "default_directions", "max_retries", "scanner.width"},
        "motion_coordinator": {"approach_speed", "transport_speed", "contact_threshold", "drop_off", "hand_arm_base"},
        "scene_sim": {"world_frame", "time_scale", "camera_rate_hz", "scene_file", "noise.pixel_noise", "hand.finger_length"},
    }
    for node, names in expected.items():
        listed = ros.call(ros.node.create_client(ListParameters, f"/{node}/list_parameters"), ListParameters.Request(), 30)
        assert names <= set(listed.result.names), (node, listed.result.names)

    get = ros.node.create_client(GetParameters, "/segmentation/get_parameters")
    value = ros.call(get, GetParameters.Request(names=["height_threshold"])).values[0]
    assert value.type == ParameterType.PARAMETER_DOUBLE and value.double_value == pytest.approx(0.005)

    setp = ros.node.create_client(SetParameters, "/segmentation/set_parameters")
    good = Parameter(name="height_threshold", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.008))
    assert ros.call(setp, SetParameters.Request(parameters=[good])).results[0].successful
    value = ros.call(get, GetParameters.Request(names=["height_threshold"])).values[0]
    assert value.double_value == pytest.approx(0.008)

    negative = Parameter(name="height_threshold", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=-1.0))
    res = ros.call(setp, SetParameters.Request(parameters=[negative])).results[0]
    assert not res.successful and "height_threshold" in res.reason
    wrong_type = Parameter(name="min_region_area", value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="many"))
    res = ros.call(setp, SetParameters.Request(parameters=[wrong_type])).results[0]
    assert not res.successful and "integer" in res.reason.lower()
    value = ros.call(get, GetParameters.Request(names=["height_threshold"])).values[0]
    assert value.double_value == pytest.approx(0.008)


def test_command_line_parameters_remaps_and_names(procs, ros, tmp_path):
    from rcl_interfaces.srv import GetParameters

    params = tmp_path / "p.yaml"
    params.write_text("/**:\n  ros__parameters:\n    min_region_area: 700\n")
    procs.start("segmentation", "--ros-args", "--params-file", str(params), "-p", "height_threshold:=0.007",
                "-r", "subscan_sets:=/lab/sets", "-r", "__node:=seg_two", "-r", "__ns:=/cell")
    assert ros.spin_until(lambda: ("seg_two", "/cell") in ros.node.get_node_names_and_namespaces(), 30)
    get = ros.node.create_client(GetParameters, "/cell/seg_two/get_parameters")
    values = ros.call(get, GetParameters.Request(names=["min_region_area", "height_threshold"]), 30).values
    assert values[0].integer_value == 700 and values[1].double_value == pytest.approx(0.007)
    assert ros.spin_until(lambda: "/lab/sets" in dict(ros.node.get_topic_names_and_types()), 10)


def test_large_image_from_rust_arrives_intact(procs, ros):
    import numpy as np
    from sensor_msgs.msg import Image

    procs.start("interop_probe")
    got = []
    ros.node.create_subscription(Image, "/probe/large_image", got.append, reliable(1, transient=True))
    assert ros.spin_until(lambda: got, 40), "no 2 MB image arrived (is FASTRTPS_DEFAULT_PROFILES_FILE set?)"
    img = got[0]
    assert (img.width, img.height, img.encoding, img.step) == (1000, 500, "32FC1", 4000)
    assert len(img.data) == 2_000_000
    pixels = np.frombuffer(bytes(img.data), dtype="<f4").reshape(500, 1000)
    assert np.array_equal(pixels, np.arange(500_000, dtype=np.float32).reshape(500, 1000))


def test_malformed_subscans_are_dropped_with_reasons_and_the_node_keeps_serving(procs, ros):
    import numpy as np
    from diagnostic_msgs.msg import DiagnosticArray
    from retrieval_msgs.msg import Subscan, SubscanSet

    from rcl_interfaces.msg import Log

    procs.start("segmentation")
    diag, rosout = [], []
    ros.node.create_subscription(DiagnosticArray, "/diagnostics", diag.append, reliable(50))
    pub = ros.node.create_publisher(SubscanSet, "/subscan_sets", reliable(10, transient=True))
    assert ros.spin_until(lambda: pub.get_subscription_count() > 0, 30)

    def subscan(width=4, height=3, encoding="32FC1", data=None, res=0.00023):
        s = Subscan(resolution_x=res, resolution_y=0.000485)
        s.range_image.width, s.range_image.height, s.range_image.encoding = width, height, encoding
        s.range_image.step = width * 4
        values = np.full(width * height, 0.02, dtype="<f4")
        s.range_image.data = data if data is not None else values.tobytes()
        return s

    bad = [
        SubscanSet(set_id=1, subscans=[subscan(data=b"\x00" * 47)]),        # data length != step * height
        SubscanSet(set_id=2, subscans=[subscan(encoding="rgb8")]),           # unknown encoding
        SubscanSet(set_id=3, subscans=[subscan(res=math.nan)]),              # NaN where a number is required
        SubscanSet(set_id=4, subscans=[]),                                   # empty set
    ]
    for m in bad:
        pub.publish(m)
        ros.spin_for(0.3)
    pub.publish(SubscanSet(set_id=5, subscans=[subscan()]))
    name = "segmentation: subscan_sets"
    assert ros.spin_until(lambda: (d := diagnostics_of(diag, name)) and d["accepted"] == "1" and d["rejected"] == "4", 30), diagnostics_of(diag, name)
    log = procs.log("segmentation")
    assert "data length 47 disagrees with step 16 x height 3" in log
    assert 'encoding "rgb8" is not 32FC1' in log
    assert "resolution_x = NaN" in log
    assert "holds no subscans" in log
    assert "subscan set 5: 1 subscans, 12 pixels accepted" in log
    # The same reasons reach /rosout, as warnings of the node, and stay in
    # its history (rcl's rosout QoS: transient local, 1000 deep) for a
    # console that subscribes after them, as rqt_console or
    # `ros2 topic echo /rosout` started late would.
    ros.node.create_subscription(Log, "/rosout", rosout.append, reliable(100, transient=True))

    def warned(n):
        return any(m.name == "segmentation" and m.level == Log.WARN and f"subscan_sets: dropped: subscan set {n}:" in m.msg for m in rosout)

    assert ros.spin_until(lambda: all(warned(n) for n in (1, 2, 3, 4)), 15), [m.msg for m in rosout]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_nodes_stop_cleanly_on_signals(procs, ros, sig):
    procs.start_nodes(NODES)
    assert ros.spin_until(lambda: set(NODES) <= ros.node_names(), 30)
    for n in NODES:
        assert procs.stop(n, sig) == 0, procs.log(n)
        log = procs.log(n)
        assert "stopping" in log
        assert "ERROR" not in log and "panicked" not in log, log
