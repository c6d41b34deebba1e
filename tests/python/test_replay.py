"""Recording, replay and inspection from Python (issue: rosbag2/MCAP,
replaying test publishers, rclpy inspection): the shipped recordings in
tests/data are replayed into single nodes over Fast DDS and their output
compared with the recorded ground truth and plan; recordings made from rclpy
open in rosbags and mcap-ros2-support; bad recordings are refused with a
reason; the inspection tool answers against the running nodes."""
import math
import os
import re
import shutil
import subprocess
import sys
import threading
import time

import pytest

from conftest import REPO, reliable

pytestmark = pytest.mark.timeout(240)

DATA = REPO / "tests" / "data"


def tool(domain, module, *args, timeout=120):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    return subprocess.run([sys.executable, "-m", f"retrieval_tools.{module}", *map(str, args)],
                          env=env, capture_output=True, text=True, timeout=timeout)


def replay_async(domain, *args):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    return subprocess.Popen([sys.executable, "-m", "retrieval_tools.replay", *map(str, args)],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def recorded(name, topic):
    from retrieval_tools.bag import Recording

    with Recording(DATA / name) as r:
        return [m for _, m in r.decoded(topic)]


def test_replayed_subscans_segment_into_the_recorded_ground_truth(procs, ros, domain_id):
    from retrieval_msgs.msg import SceneObjects

    procs.start("segmentation")
    scenes = []
    ros.node.create_subscription(SceneObjects, "/scene_objects", scenes.append, reliable(5, transient=True))
    p = replay_async(domain_id, DATA / "single_scan", "--topics", "/subscan_sets", "--rate", "0")
    assert ros.spin_until(lambda: scenes, 60), "no scene from the replayed subscans"
    out, _ = p.communicate(timeout=60)
    assert p.returncode == 0, out
    truth = recorded("single_scan", "/scene_sim/ground_truth")[-1].objects
    assert len(truth) == 1
    got = [o for o in scenes[-1].objects if o.status == 0]
    assert len(got) == 1, scenes[-1].objects
    t, o = truth[0], got[0]
    # Stated tolerances: centroid 3 mm; the world-frame half extents (the
    # fit may label a box's axes differently: upright or lying) 4 mm each,
    # the rows of this fast scan being 1.7 mm apart.
    assert math.dist((o.x, o.y, o.z), (t.x, t.y, t.z)) < 0.003
    (ox, oy, oz), (tx, ty, tz) = extents(o), extents(t)
    assert abs(oz - tz) < 0.004, (extents(o), extents(t))
    for a, b in zip(sorted([ox, oy]), sorted([tx, ty])):
        assert abs(a - b) < 0.004, (extents(o), extents(t))


def extents(o):
    """World-axis half extents of a box-like superquadric: |R| a, with R the
    paper's Z-Y-Z Euler rotation."""
    import numpy as np

    def rz(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    def ry(a):
        return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])

    r = rz(o.phi) @ ry(o.theta) @ rz(o.psi)
    e = np.abs(r) @ np.array([o.a1, o.a2, o.a3])
    return tuple(float(v) for v in e)


def test_replayed_scene_objects_give_the_recorded_plan(procs, ros, domain_id):
    from retrieval_msgs.msg import GraspPlan

    procs.start("retrieval_planner")
    plans = []
    ros.node.create_subscription(GraspPlan, "/grasp_plan", plans.append, reliable(5, transient=True))
    r = tool(domain_id, "replay", DATA / "cluster_scene", "--topics", "/scene_objects", "--rate", "0")
    assert r.returncode == 0, r.stderr
    assert ros.spin_until(lambda: plans, 30), "no plan for the replayed scene"
    want = recorded("cluster_scene", "/grasp_plan")[-1]
    got = plans[-1]
    assert got.graspable == want.graspable and got.object_id == want.object_id
    assert (got.grasp_type, got.approach) == (want.grasp_type, want.approach)
    for pose in ("pre_grasp_pose", "grasp_pose", "lift_pose"):
        a, b = getattr(got, pose), getattr(want, pose)
        assert math.dist((a.position.x, a.position.y, a.position.z), (b.position.x, b.position.y, b.position.z)) < 1e-6
        dot = abs(a.orientation.x * b.orientation.x + a.orientation.y * b.orientation.y
                  + a.orientation.z * b.orientation.z + a.orientation.w * b.orientation.w)
        assert dot > 1 - 1e-9
    assert abs(got.transport_height - want.transport_height) < 1e-9
    assert len(got.rejected) == len(want.rejected)


def test_a_recording_made_from_rclpy_opens_in_rosbags_and_mcap_readers(procs, domain_id, tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    procs.start("scene_sim", "--ros-args", "-p", "scene_file:=three_separated", "-p", "time_scale:=10.0")
    procs.start("gus")
    procs.start("image_coordinator", "--ros-args", "-p", "time_scale:=10.0")
    out = tmp_path / "rec"
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    rec = subprocess.Popen([sys.executable, "-m", "retrieval_tools.record", "-o", str(out),
                            "--exclude", "^/parameter_events$|^/stripe_frames$"], env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    # The goal goes out once the recorder has subscribed to the action's
    # feedback (volatile: what is sent before is not recorded).
    lines = []
    reader = threading.Thread(target=lambda: lines.extend(rec.stdout), daemon=True)
    reader.start()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not any("recording /scan_region/_action/feedback" in ln for ln in lines):
        time.sleep(0.2)
    time.sleep(2.0)
    try:
        r = tool(domain_id, "inspector", "--timeout", "60", "send-goal", "/scan_region",
                 "{length_x: 0.1, length_y: 0.1, directions: 1, scan_velocity: 0.1, world_from_region: {orientation: {w: 1.0}}}",
                 timeout=200)
        assert r.returncode == 0 and "success: true" in r.stdout, r.stdout + r.stderr
        assert "feedback:" in r.stdout
    finally:
        rec.send_signal(2)
        rec.wait(timeout=30)
        reader.join(timeout=10)
    log = "".join(lines)
    assert rec.returncode == 0, log
    from retrieval_tools.bag import Recording

    with Recording(out) as bag:
        topics = {t.name: t for t in bag.topics()}
        for name in ("/tf", "/subscan_sets", "/scene_sim/ground_truth", "/scan_region/_action/feedback",
                     "/scan_region/_action/status"):
            assert name in topics and topics[name].count > 0, (name, log)
        # The arm driver's action and joint states are recorded too.
        assert topics["/scanner_arm/follow_joint_trajectory/_action/status"].count > 0, log
        assert topics["/scanner_arm/follow_joint_trajectory/_action/feedback"].count > 0, log
        assert topics["/scanner_arm/joint_states"].count > 0, log
        assert topics["/tf"].type_name == "tf2_msgs/msg/TFMessage"
        (sset,) = [m for _, m in bag.decoded("/subscan_sets")]
        assert sset.subscans[0].range_image.encoding == "32FC1"
        fb = [m for _, m in bag.decoded("/scan_region/_action/feedback")]
        assert fb and fb[-1].feedback.subscans_total >= 1
    mcap_file = next(out.glob("*.mcap"))
    with open(mcap_file, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        encodings = {s.name: s.encoding for s in summary.schemas.values()}
        assert encodings["tf2_msgs/msg/TFMessage"] == "ros2msg"
        # Action parts carry the action's IDL, as rosbag2 writes them.
        assert encodings["retrieval_msgs/action/ScanRegion_FeedbackMessage"] == "ros2idl"
        seen = {}
        for _, channel, _, msg in reader.iter_decoded_messages(topics=["/tf", "/scene_sim/ground_truth", "/subscan_sets"]):
            seen.setdefault(channel.topic, msg)
    assert len(seen["/scene_sim/ground_truth"].objects) == 3
    assert seen["/tf"].transforms[0].header.frame_id
    assert seen["/subscan_sets"].subscans[0].range_image.width == 587


def _write_bag(path, topic, type_name, payloads, msgdef=None, rihs="RIHS01_" + "0" * 64):
    from rosbags.rosbag2 import StoragePlugin, Writer

    from retrieval_tools.types import definition, typestore

    w = Writer(path, version=8, storage_plugin=StoragePlugin.MCAP)
    w.open()
    if msgdef is None:
        msgdef, rihs = definition(typestore(), type_name)
    c = w.add_connection(topic, type_name, msgdef=msgdef, rihs01=rihs)
    for i, p in enumerate(payloads):
        w.write(c, 1_000_000_000 + i, p)
    w.close()


def test_bad_recordings_are_refused_with_their_reason(domain_id, tmp_path):
    # Not a recording at all.
    r = tool(domain_id, "replay", tmp_path / "nothing")
    assert r.returncode == 2 and "no such recording" in r.stderr
    # Truncated: the MCAP file cut in the middle of its data.
    cut = tmp_path / "cut"
    shutil.copytree(DATA / "single_scan", cut)
    f = next(cut.glob("*.mcap"))
    f.write_bytes(f.read_bytes()[: f.stat().st_size // 2])
    r = tool(domain_id, "replay", cut, "--rate", "0", "--wait-subscribers", "0")
    assert r.returncode == 2 and ("truncated or corrupt" in r.stderr or "cannot open" in r.stderr), r.stderr
    # Of another message type than asked for.
    r = tool(domain_id, "replay", DATA / "cluster_scene", "--topics", "/scene_objects",
             "--type", "retrieval_msgs/msg/SubscanSet", "--wait-subscribers", "0")
    assert r.returncode == 2 and "holds retrieval_msgs/msg/SceneObjects, not retrieval_msgs/msg/SubscanSet" in r.stderr
    # Of a schema this environment does not know.
    unknown = tmp_path / "unknown"
    _write_bag(unknown, "/mystery", "mystery_msgs/msg/Thing", [b"\x00\x01\x00\x00\x01\x00\x00\x00"],
               msgdef="int32 value\n")
    r = tool(domain_id, "replay", unknown, "--topics", "/mystery", "--wait-subscribers", "0")
    assert r.returncode == 2 and "unknown schema" in r.stderr and "mystery_msgs/msg/Thing" in r.stderr
    # A topic the recording does not have.
    r = tool(domain_id, "replay", DATA / "single_scan", "--topics", "/nope", "--wait-subscribers", "0")
    assert r.returncode == 2 and "no topic /nope" in r.stderr


def test_replayed_garbage_is_rejected_by_the_node_which_keeps_serving(procs, ros, domain_id, tmp_path):
    from retrieval_msgs.msg import SceneObjects

    from retrieval_tools.bag import Recording
    from retrieval_tools.types import typestore

    store = typestore()
    with Recording(DATA / "single_scan") as bag:
        ((_, good),) = bag.decoded("/subscan_sets", store)
        raw = next(d for t, _, _, d in bag.messages(["/subscan_sets"]))
    # A set whose image data is shorter than height x step says.
    img = good.subscans[0].range_image
    img.data = img.data[: len(img.data) // 3]
    short = bytes(store.serialize_cdr(good, "retrieval_msgs/msg/SubscanSet"))
    # Bytes that are no SubscanSet at all (a valid CDR header, then noise).
    noise = b"\x00\x01\x00\x00" + bytes(range(256)) * 4
    garbage = tmp_path / "garbage"
    _write_bag(garbage, "/subscan_sets", "retrieval_msgs/msg/SubscanSet", [short, noise])
    procs.start("segmentation")
    scenes = []
    ros.node.create_subscription(SceneObjects, "/scene_objects", scenes.append, reliable(5))
    r = tool(domain_id, "replay", garbage, "--rate", "0")
    assert r.returncode == 0, r.stderr
    ros.spin_for(3.0)
    assert not scenes, "nothing is published for garbage"
    log = procs.log("segmentation")
    assert "dropped" in log, log
    # Still serving: the good recording is segmented.
    good_bag = tmp_path / "good"
    _write_bag(good_bag, "/subscan_sets", "retrieval_msgs/msg/SubscanSet", [raw])
    r = tool(domain_id, "replay", good_bag, "--rate", "0")
    assert r.returncode == 0, r.stderr
    assert ros.spin_until(lambda: scenes, 30)
    assert any(o.status == 0 for o in scenes[-1].objects)


def test_the_inspection_tool_answers_against_the_running_nodes(procs, domain_id):
    import yaml

    procs.start("scene_sim", "--ros-args", "-p", "scene_file:=single")
    procs.start("retrieval_planner")
    r = tool(domain_id, "replay", DATA / "cluster_scene", "--topics", "/scene_objects", "--rate", "0")
    assert r.returncode == 0, r.stderr
    r = tool(domain_id, "inspector", "nodes")
    assert r.returncode == 0 and "/retrieval_planner" in r.stdout and "/scene_sim" in r.stdout, r.stdout
    r = tool(domain_id, "inspector", "topics")
    assert "/grasp_plan [retrieval_msgs/msg/GraspPlan]" in r.stdout and "/tf [tf2_msgs/msg/TFMessage]" in r.stdout
    r = tool(domain_id, "inspector", "echo", "/grasp_plan")
    assert r.returncode == 0, r.stderr
    plan = yaml.safe_load(r.stdout.split("\n---")[0])
    want = recorded("cluster_scene", "/grasp_plan")[-1]
    assert plan["object_id"] == want.object_id
    r = tool(domain_id, "inspector", "scene", "/scene_sim/ground_truth")
    assert r.returncode == 0 and "1 objects" in r.stdout, r.stdout
    r = tool(domain_id, "inspector", "plan")
    assert r.returncode == 0 and re.search(rf"^object_id\s+{want.object_id}\s*$", r.stdout, re.M), r.stdout
    r = tool(domain_id, "inspector", "hz", "/tf", "--window", "2")
    assert r.returncode == 0 and "average rate" in r.stdout, r.stdout + r.stderr
    rate = float(r.stdout.split("average rate ")[1].split(" Hz")[0])
    assert rate > 1.0
    r = tool(domain_id, "inspector", "bw", "/tf", "--window", "2")
    assert r.returncode == 0 and "KiB/s" in r.stdout
    r = tool(domain_id, "inspector", "call", "/retrieval_planner/plan", "{current_wrist: {orientation: {w: 1.0}}}")
    assert r.returncode == 0, r.stderr
    answer = yaml.safe_load(r.stdout)
    assert "success" in answer and "plan" in answer
    # What is not there is said, with exit code 2.
    r = tool(domain_id, "inspector", "--timeout", "2", "echo", "/no_such_topic")
    assert r.returncode == 2 and "no topic /no_such_topic" in r.stderr
    r = tool(domain_id, "inspector", "call", "/retrieval_planner/plan", "{no_field: 1}")
    assert r.returncode == 2 and "no field 'no_field'" in r.stderr
