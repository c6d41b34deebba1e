"""The nodes on the wire as a Jazzy user meets them with rclpy and the ros2
tools: parameters of every node listed, read and described in one call
(large service replies), refusals that name the bound, late joiners that get
the newest sample only, RIHS01 type hashes equal to rosidl's, /clock as
rosgraph_msgs/Clock with use_sim_time, inputs fed by a default-QoS publisher,
and multi-megabyte service requests and replies both ways.

Each test has its own ROS domain and stops every process it starts."""
import json
import re
import time

import pytest

from conftest import NODES, REPO, reliable

pytestmark = pytest.mark.timeout(240)


def venv_share():
    import rclpy

    # rclpy lives in <venv>/lib/pythonX/site-packages; rosidl's files in <venv>/share.
    from pathlib import Path

    p = Path(rclpy.__file__).resolve()
    while p.name != "lib":
        p = p.parent
    return p.parent / "share"


def rosidl_hash(ros_type):
    """The RIHS01 hash rosidl computed for a type (`pkg/kind/Name`)."""
    pkg, kind, name = ros_type.split("/")
    base = name
    for suffix in ("_Request", "_Response", "_FeedbackMessage", "_Feedback", "_Goal", "_Result"):
        if kind in ("srv", "action") and base.endswith(suffix):
            base = base[: -len(suffix)]
    base = re.sub(r"_(SendGoal|GetResult)$", "", base)
    doc = json.loads((venv_share() / pkg / kind / f"{base}.json").read_text())
    return {h["type_name"]: h["hash_string"] for h in doc["type_hashes"]}[ros_type]


def hash_str(h):
    s = str(h)
    m = re.search(r"RIHS01_[0-9a-f]{64}", s)
    if m:
        return m.group(0)
    # rclpy's TypeHash: version and value bytes.
    return f"RIHS{int(h.version):02d}_" + bytes(h.value).hex()


def call(ros, srv_type, name, request, timeout=30.0):
    client = ros.node.create_client(srv_type, name)
    try:
        return ros.call(client, request, timeout=timeout)
    finally:
        ros.node.destroy_client(client)


def test_every_parameter_of_every_node_is_read_and_described_in_one_call(procs, ros):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters

    procs.start_nodes(NODES)
    for node in NODES:
        names = list(call(ros, ListParameters, f"/{node}/list_parameters", ListParameters.Request()).result.names)
        assert len(names) > 10, (node, names)
        values = call(ros, GetParameters, f"/{node}/get_parameters", GetParameters.Request(names=names)).values
        assert len(values) == len(names), node
        assert all(v.type != ParameterType.PARAMETER_NOT_SET for v in values), node
        descs = call(ros, DescribeParameters, f"/{node}/describe_parameters", DescribeParameters.Request(names=names)).descriptors
        assert [d.name for d in descs] == names, node
        missing = [d.name for d in descs if d.name != "use_sim_time" and not d.description]
        assert not missing, f"{node}: no description for {missing}"
        assert not any("description missing" in d.description for d in descs), node

    # A bounded parameter shows its range; a set outside it is refused with the bound.
    (d,) = call(ros, DescribeParameters, "/segmentation/describe_parameters", DescribeParameters.Request(names=["min_fit_quality"])).descriptors
    assert "Explained fraction" in d.description
    assert [(r.from_value, r.to_value) for r in d.floating_point_range] == [(0.0, 1.0)]
    (d,) = call(ros, DescribeParameters, "/image_coordinator/describe_parameters", DescribeParameters.Request(names=["default_directions"])).descriptors
    assert "one of 1, 2, 4" in d.additional_constraints
    bad = Parameter(name="min_fit_quality", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=1.5))
    (r,) = call(ros, SetParameters, "/segmentation/set_parameters", SetParameters.Request(parameters=[bad])).results
    assert not r.successful
    assert all(s in r.reason for s in ("min_fit_quality", "1.5", "range [0, 1]")), r.reason
    cross = Parameter(name="split_below_quality", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.5))
    (r,) = call(ros, SetParameters, "/segmentation/set_parameters", SetParameters.Request(parameters=[cross])).results
    assert not r.successful and "split_below_quality = 0.5 must be >= min_fit_quality" in r.reason, r.reason
    good = Parameter(name="min_fit_quality", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.7))
    (r,) = call(ros, SetParameters, "/segmentation/set_parameters", SetParameters.Request(parameters=[good])).results
    assert r.successful, r.reason
    # The simulator reads its parameters once, at its start: they are read-only.
    (d,) = call(ros, DescribeParameters, "/scene_sim/describe_parameters", DescribeParameters.Request(names=["time_scale"])).descriptors
    assert d.read_only
    ts = Parameter(name="time_scale", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=8.0))
    (r,) = call(ros, SetParameters, "/scene_sim/set_parameters", SetParameters.Request(parameters=[ts])).results
    assert not r.successful and "time_scale" in r.reason and "read-only" in r.reason, r.reason


def small_subscan():
    import numpy as np
    from retrieval_msgs.msg import Subscan

    s = Subscan(resolution_x=0.00023, resolution_y=0.000485)
    s.range_image.width, s.range_image.height, s.range_image.encoding = 4, 3, "32FC1"
    s.range_image.step = 16
    s.range_image.data = np.full(12, 0.02, dtype="<f4").tobytes()
    s.world_from_image.orientation.w = 1.0
    return s


def test_default_qos_publisher_feeds_segmentation_and_late_joiners_get_the_newest_only(procs, ros):
    from rclpy.qos import QoSProfile
    from retrieval_msgs.msg import SceneObjects, SubscanSet
    from sensor_msgs.msg import Image

    procs.start("segmentation")
    # A plain rclpy publisher (reliable, volatile, keep last 10), as `ros2 topic pub` uses.
    pub = ros.node.create_publisher(SubscanSet, "/subscan_sets", QoSProfile(depth=10))
    assert ros.spin_until(lambda: pub.get_subscription_count() > 0, 30), "segmentation's input does not match a default-QoS publisher"
    scenes = []
    ros.node.create_subscription(SceneObjects, "/scene_objects", scenes.append, reliable(10))
    for set_id in (11, 12, 13):
        msg = SubscanSet(set_id=set_id, subscans=[small_subscan()], length_x=0.001, length_y=0.001)
        msg.world_from_region.orientation.w = 1.0
        pub.publish(msg)
        assert ros.spin_until(lambda: any(s.set_id == set_id for s in scenes), 30), f"set {set_id} not segmented"

    # Late joiners of the transient-local, keep-last-1 outputs get one sample: the newest.
    late_scenes, late_maps = [], []
    ros.node.create_subscription(SceneObjects, "/scene_objects", late_scenes.append, reliable(20, transient=True))
    ros.node.create_subscription(Image, "/height_map", late_maps.append, reliable(20, transient=True))
    assert ros.spin_until(lambda: late_scenes and late_maps, 20)
    ros.spin_for(2.0)
    assert [s.set_id for s in late_scenes] == [13]
    assert len(late_maps) == 1
    stamp = lambda m: m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec  # noqa: E731
    assert abs(stamp(late_maps[0]) - stamp(late_scenes[0])) < 0.1  # the map of set 13


def test_type_hashes_equal_rosidls_and_the_table_is_current(procs, ros):
    # The committed table is rosidl's output for msgs/ as it is.
    table = dict(re.findall(r'\(\s*"([^"]+)",\s*"(RIHS01_[0-9a-f]{64})",?\s*\)', (REPO / "msgs/src/type_hashes.rs").read_text()))
    assert len(table) > 100
    stale = {t: h for t, h in table.items() if rosidl_hash(t) != h}
    assert not stale, f"msgs/src/type_hashes.rs is stale (run msgs/scripts/gen_type_hashes.py): {stale}"

    procs.start("segmentation")
    procs.start("retrieval_planner")
    wanted = {
        ("/scene_objects", "pub", "segmentation"): "retrieval_msgs/msg/SceneObjects",
        ("/subscan_sets", "sub", "segmentation"): "retrieval_msgs/msg/SubscanSet",
        ("/height_map", "pub", "segmentation"): "sensor_msgs/msg/Image",
        ("/scene_objects", "sub", "retrieval_planner"): "retrieval_msgs/msg/SceneObjects",
        ("/grasp_plan", "pub", "retrieval_planner"): "retrieval_msgs/msg/GraspPlan",
        ("/rosout", "pub", "retrieval_planner"): "rcl_interfaces/msg/Log",
        ("/parameter_events", "pub", "segmentation"): "rcl_interfaces/msg/ParameterEvent",
    }

    def seen():
        out = {}
        for (topic, kind, node), _ in wanted.items():
            get = ros.node.get_publishers_info_by_topic if kind == "pub" else ros.node.get_subscriptions_info_by_topic
            infos = get(topic, no_mangle=not topic.startswith("/"))
            for i in infos:
                if i.node_name == node:
                    out[(topic, kind, node)] = hash_str(i.topic_type_hash)
        return out

    # The two halves of a service are types of their own (DDS names, as rmw mangles them).
    wanted[("rr/segmentation/fitReply", "pub", "segmentation")] = "retrieval_msgs/srv/FitRangeImage_Response"
    wanted[("rq/segmentation/fitRequest", "sub", "segmentation")] = "retrieval_msgs/srv/FitRangeImage_Request"
    assert ros.spin_until(lambda: len(seen()) == len(wanted), 30), seen()
    got = seen()
    for key, ros_type in wanted.items():
        assert got[key] == rosidl_hash(ros_type), (key, got[key])


def test_clock_is_rosgraph_clock_and_use_sim_time_follows_it(procs, ros):
    from builtin_interfaces.msg import Time
    from rcl_interfaces.msg import Parameter, ParameterEvent, ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, SetParameters
    from rosgraph_msgs.msg import Clock

    procs.start("segmentation", "--ros-args", "-p", "use_sim_time:=true")
    clock = ros.node.create_publisher(Clock, "/clock", 10)
    assert ros.spin_until(lambda: clock.get_subscription_count() > 0, 30), "no /clock subscription matches a rosgraph_msgs/Clock publisher"
    types = dict(ros.node.get_topic_names_and_types())
    assert types["/clock"] == ["rosgraph_msgs/msg/Clock"], types["/clock"]
    (v,) = call(ros, GetParameters, "/segmentation/get_parameters", GetParameters.Request(names=["use_sim_time"])).values
    assert v.bool_value

    events = []
    ros.node.create_subscription(ParameterEvent, "/parameter_events", events.append, reliable(50))
    for _ in range(20):
        clock.publish(Clock(clock=Time(sec=1234, nanosec=5)))
        ros.spin_for(0.1)
    p = Parameter(name="height_threshold", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.006))
    (r,) = call(ros, SetParameters, "/segmentation/set_parameters", SetParameters.Request(parameters=[p])).results
    assert r.successful, r.reason
    assert ros.spin_until(lambda: [e for e in events if e.node == "/segmentation" and e.changed_parameters], 10)
    (e,) = [e for e in events if e.node == "/segmentation" and e.changed_parameters]
    assert (e.stamp.sec, e.stamp.nanosec) == (1234, 5), e.stamp


def test_service_requests_and_replies_of_megabytes_both_ways(procs, ros):
    from retrieval_msgs.srv import FitRangeImage, PlanGrasp
    from std_msgs.msg import String

    import numpy as np

    n = 4_000_000
    text = ("0123456789abcdef" * (n // 16 + 1))[:n]
    # rclpy server, Rust client.
    ros.node.create_service(PlanGrasp, "/py/big_reply", lambda req, resp: PlanGrasp.Response(success=True, message=text[: int(req.current_wrist.position.x)]))
    verdicts = []
    ros.node.create_subscription(String, "/probe/verdicts", lambda m: verdicts.append(m.data), reliable(100))
    ros.node.create_subscription(String, "/probe2/verdicts", lambda m: verdicts.append("probe2 " + m.data), reliable(100))
    procs.start("interop_probe")
    # A second Rust participant that calls the first one's server.
    procs.start("interop_probe", "--ros-args", "-r", "__node:=probe2", "-r", "probe/big_reply:=/probe2/big_reply",
                "-r", "py/big_reply:=/probe/big_reply", "-r", "probe/commands:=/probe2/commands",
                "-r", "probe/verdicts:=/probe2/verdicts", name="probe2")

    # Rust server, rclpy client: a 1,520-byte reply (one datagram's payload and a
    # bit: the size that used to be lost) and a 4 MB one.
    for size in (1520, n):
        req = PlanGrasp.Request()
        req.current_wrist.position.x = float(size)
        req.current_wrist.orientation.w = 1.0
        t0 = time.monotonic()
        resp = call(ros, PlanGrasp, "/probe/big_reply", req, timeout=60)
        assert resp.message == text[:size], (size, len(resp.message))
        print(f"rclpy <- Rust reply of {size} bytes in {time.monotonic() - t0:.2f} s")

    cmd = ros.node.create_publisher(String, "/probe/commands", reliable())
    cmd2 = ros.node.create_publisher(String, "/probe2/commands", reliable())

    def done():
        if not any(v == f"big reply {n} ok" or v.startswith(f"big reply {n} MISMATCH") for v in verdicts):
            cmd.publish(String(data=f"big_client {n}"))
        if not any(v.startswith(f"probe2 big reply {n}") for v in verdicts):
            cmd2.publish(String(data=f"big_client {n}"))
        return any(v.startswith("big reply") for v in verdicts) and any(v.startswith("probe2 big reply") for v in verdicts)

    assert ros.spin_until(done, 120, step=1.0), verdicts
    assert f"big reply {n} ok" in verdicts, verdicts          # Rust client, rclpy server
    assert f"probe2 big reply {n} ok" in verdicts, verdicts   # Rust client, Rust server

    # A 4 MB request, rclpy client to a Rust server: a 1024 x 1024 32FC1 image.
    procs.start("segmentation")
    req = FitRangeImage.Request(resolution_x=0.0005, resolution_y=0.0005)
    img = req.range_image
    img.width = img.height = 1024
    img.encoding, img.step = "32FC1", 4096
    heights = np.zeros((1024, 1024), dtype="<f4")
    heights[400:600, 400:600] = 0.03
    img.data = heights.tobytes()
    req.world_from_image.orientation.w = 1.0
    resp = call(ros, FitRangeImage, "/segmentation/fit", req, timeout=90)
    assert resp.success, resp.message
    assert len(resp.scene.objects) == 1, resp.message


def test_nodes_started_in_the_same_instant_are_all_seen_by_a_running_rclpy_participant(procs, ros):
    # The six nodes start at once (no stagger) while an rclpy participant is
    # already up, three times over. Before the fix (rustdds change 13 in
    # third_party/PATCHES.md) 11 of 18 such starts left rclpy without some of
    # the nodes for good: our quick SPDP responses reached Fast DDS while it
    # took in our SEDP data, and it dropped that data.
    from conftest import NODES

    for round_ in range(3):
        for n in NODES:
            procs.start(n, name=f"{n}_{round_}")
        seen = ros.spin_until(lambda: set(NODES) <= set(ros.node.get_node_names()), 15)
        missing = sorted(set(NODES) - set(ros.node.get_node_names()))
        assert seen, f"round {round_}: rclpy never saw {missing}"
        for n in NODES:
            procs.stop(f"{n}_{round_}")
        assert ros.spin_until(lambda: not set(NODES) & set(ros.node.get_node_names()), 15), \
            f"round {round_}: stopped nodes still listed: {ros.node.get_node_names()}"


def test_an_endpoint_a_live_node_drops_leaves_the_graph_at_once(procs, ros):
    # A publisher the probe drops while it keeps running must leave rclpy's
    # graph at once, not when the node stops: Fast DDS finds the disposed
    # endpoint only by the key hash in the dispose's inline QoS.
    from std_msgs.msg import String

    verdicts = []
    ros.node.create_subscription(String, "/probe/verdicts", lambda m: verdicts.append(m.data), reliable(100))
    procs.start("interop_probe")
    assert ros.spin_until(lambda: ros.node.count_publishers("/probe/ephemeral") == 1, 30)
    cmd = ros.node.create_publisher(String, "/probe/commands", reliable())

    def dropped():
        if "dropped ephemeral" not in verdicts:
            cmd.publish(String(data="drop_ephemeral"))
        return "dropped ephemeral" in verdicts

    assert ros.spin_until(dropped, 30, step=0.5), verdicts
    t0 = time.monotonic()
    assert ros.spin_until(lambda: ros.node.count_publishers("/probe/ephemeral") == 0, 5), \
        "the dropped publisher is still in the graph 5 s later"
    print(f"dropped publisher left the graph {time.monotonic() - t0:.2f} s after the verdict")
    assert procs.procs["interop_probe"][0].poll() is None, "the probe stopped"
    assert ros.spin_until(lambda: "interop_probe" in ros.node.get_node_names(), 10), ros.node.get_node_names()


def test_goal_response_comes_before_the_first_feedback_and_best_effort_gets_large_images(procs, ros):
    from rclpy.action import ActionClient
    from rclpy.qos import qos_profile_sensor_data
    from retrieval_msgs.action import ScanRegion
    from sensor_msgs.msg import Image

    procs.start("interop_probe")
    # A best-effort subscriber (qos_profile_sensor_data) of the probe's 2 MB image.
    images = []
    ros.node.create_subscription(Image, "/probe/large_image", images.append, qos_profile_sensor_data)
    # A client made as the server appears, the goal sent as soon as it is ready:
    # the probe sends its first feedback right after accepting.
    client = ActionClient(ros.node, ScanRegion, "/probe/scan_region")
    assert ros.spin_until(lambda: client.server_is_ready(), 30)
    for rows in (3, 2):
        order = []
        future = {}

        def on_feedback(fb):
            order.append(("feedback", future["f"].done()))

        future["f"] = client.send_goal_async(ScanRegion.Goal(length_x=0.1, length_y=0.1, rows=rows, cols=1), feedback_callback=on_feedback)
        handle = ros.wait_future(future["f"], 20)
        assert handle.accepted
        ros.wait_future(handle.get_result_async(), 20)
        ros.spin_for(0.3)
        assert len(order) == rows, order
        assert all(done for _, done in order), f"a feedback came before the goal response: {order}"
    assert ros.spin_until(lambda: len(images) >= 3, 30), f"best-effort subscriber got {len(images)} large images"
    assert len(images[0].data) == 2_000_000

