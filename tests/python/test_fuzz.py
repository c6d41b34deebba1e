"""Every subscribed topic of every node fed thousands of malformed samples
while the cell is up: serialized samples cut short (never decodable), random
bytes under the right type, byte-flipped good samples, and structured
mutations of valid messages (NaN, infinities, negative and huge sizes,
empty arrays, wrong encodings, mismatched lengths). No node may crash or
grow without bound, `/diagnostics` must count the rejections of each input
with the last reason, and afterwards a retrieval must run as usual: every
input serves good messages again.

The inputs are the nodes' subscriptions of the README's architecture table
(the simulator subscribes to nothing a stand-in driver does not feed), and,
from a plain DDS writer, every node's own services and every action's goal
requests (raw requests; their decodable bad requests have their tests
elsewhere: test_arm_driver, test_scanning, test_retrieval, test_planner,
test_segmentation)."""
import math
import os
import random

import pytest

from conftest import diagnostics_of, reliable
from test_retrieval import retrieve, start_all, truth_log

pytestmark = pytest.mark.timeout(600)

CUT, RANDOM, FLIPPED, REPEAT = 1000, 300, 300, 20


def rss_kb(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def rejected(diag, name):
    """The rejections `/diagnostics` counts for `name` so far (0 before any)."""
    return int((diagnostics_of(diag, name) or {}).get("rejected", 0))


def cell_under_flood(procs, ros):
    """The cell up (scene `single`) with the hand arm's state flowing, a
    `/diagnostics` subscription and the truth log: (diagnostics, truth logs,
    each process's pid, its resident memory before the flood)."""
    from diagnostic_msgs.msg import DiagnosticArray

    diag = []
    ros.node.create_subscription(DiagnosticArray, "/diagnostics", diag.append, reliable(500))
    logs = truth_log(ros)
    start_all(procs, "single")
    # Everyone up and the hand arm's state flowing before the flood.
    assert ros.spin_until(lambda: diagnostics_of(diag, "motion_coordinator: hand_arm/joint_states"), 60)
    pids = {n: p.pid for n, (p, _) in procs.procs.items()}
    return diag, logs, pids, {n: rss_kb(pid) for n, pid in pids.items()}


def check_survived(procs, pids, before):
    """No node died; memory stayed within 128 MB of where it was."""
    for n, (p, _) in procs.procs.items():
        assert p.poll() is None, (n, procs.log(n)[-3000:])
    after = {n: rss_kb(pid) for n, pid in pids.items()}
    for n in pids:
        print(f"{n}: resident {before[n] // 1024} MB before, {after[n] // 1024} MB after; "
              f"{procs.log(n).count('[WARN]')} warnings logged")
        assert after[n] < before[n] + 128 * 1024, (n, before[n], after[n])


def check_a_retrieval_clears(ros, logs):
    """The cell still works: a retrieval clears the table."""
    r = retrieve(ros)
    assert r.success and r.objects_removed == 1, r.message
    assert ros.spin_until(lambda: logs and logs[-1]["removed"] == [1], 10), logs[-1:]


def structured():
    """Per topic: (type, good message, [malformed variants]) — valid CDR, bad content."""
    from retrieval_msgs.msg import ScanTrigger, SceneObject, SceneObjects, StripeFrame, Subscan, SubscanSet, TactileState
    from sensor_msgs.msg import JointState

    def subscan(**kw):
        s = Subscan(set_id=7, resolution_x=0.00023, resolution_y=0.000485)
        img = s.range_image
        img.width, img.height, img.encoding, img.step = 4, 3, "32FC1", 16
        img.data = bytes(48)
        for k, v in kw.items():
            if k.startswith("img_"):
                setattr(img, k[4:], v)
            else:
                setattr(s, k, v)
        return s

    def scene(*objects):
        return SceneObjects(set_id=7, objects=list(objects))

    def obj(i, **kw):
        o = SceneObject(id=i, a1=0.02, a2=0.02, a3=0.03, e1=0.1, e2=1.0)
        for k, v in kw.items():
            setattr(o, k, v)
        return o

    def tactile(outer, inner):
        return TactileState(outer_contacts=outer, inner_contacts=inner)

    def joints(prefix, names=None, position=None):
        names = names if names is not None else [f"{prefix}_joint{k}" for k in range(1, 7)]
        return JointState(name=names, position=position if position is not None else [0.0] * len(names))

    nan, inf = math.nan, math.inf
    return {
        "/subscans": (Subscan, subscan(), [
            subscan(img_encoding="rgb8"), subscan(resolution_x=nan), subscan(resolution_y=-1.0),
            subscan(img_data=bytes(47)), subscan(img_width=1 << 30, img_step=1 << 31),
            subscan(img_height=0, img_data=b""), subscan(resolution_x=inf)]),
        "/subscan_sets": (SubscanSet, SubscanSet(set_id=5, subscans=[subscan()]), [
            SubscanSet(set_id=1), SubscanSet(set_id=2, subscans=[subscan(img_encoding="mono8")]),
            SubscanSet(set_id=3, subscans=[subscan(resolution_y=nan)]),
            SubscanSet(set_id=4, subscans=[subscan(img_data=bytes(3))])]),
        "/scene_objects": (SceneObjects, scene(obj(1)), [
            scene(obj(1), obj(1)), scene(obj(2), obj(3), obj(2))]),
        "/tactile": (TactileState, tactile([0.0] * 3, [0.0] * 3), [
            tactile([nan, 0.0, 0.0], [0.0] * 3), tactile([0.0] * 3, [inf, 0.0, 0.0]),
            tactile([-1.0, 0.0, 0.0], [0.0] * 3), tactile([], []), tactile([0.0] * 3, [0.0] * 2)]),
        "/hand_arm/joint_states": (JointState, None, [
            joints("hand", position=[nan] * 6), joints("hand", position=[inf] + [0.0] * 5),
            joints("hand", names=[]), joints("hand", position=[0.0] * 3), joints("hand", names=["a", "b"])]),
        "/scanner_arm/joint_states": (JointState, None, [
            joints("scanner", position=[nan] * 6), joints("scanner", names=[]),
            joints("scanner", position=[0.0] * 2), joints("scanner", names=["x"] * 6)]),
        "/scan_trigger": (ScanTrigger, None, [
            ScanTrigger(command=7, set_id=99), ScanTrigger(command=ScanTrigger.STOP, set_id=98)]),
        "/stripe_frames": (StripeFrame, None, [StripeFrame(set_id=97)]),
    }


# Inputs whose subscription keeps the newest sample only (qos::inputs).
KEEP_NEWEST = {"/subscan_sets", "/scene_objects"}

# topic -> the (node, diagnostics input) that count it
COUNTED = {
    "/subscans": [("image_coordinator", "subscans")],
    "/subscan_sets": [("segmentation", "subscan_sets")],
    "/scene_objects": [("retrieval_planner", "scene_objects"), ("motion_coordinator", "scene_objects")],
    "/tactile": [("motion_coordinator", "tactile")],
    "/hand_arm/joint_states": [("motion_coordinator", "hand_arm/joint_states")],
    "/scanner_arm/joint_states": [("image_coordinator", "scanner_arm/joint_states")],
    "/scan_trigger": [("gus", "scan_trigger")],
    "/stripe_frames": [("gus", "stripe_frames")],
}


def test_every_input_survives_thousands_of_malformed_samples_counts_them_and_serves_afterwards(procs, ros):
    from rclpy.serialization import serialize_message

    rng = random.Random(20261219)
    diag, logs, pids, before = cell_under_flood(procs, ros)
    sent = {}
    for topic, (msg_type, good, variants) in structured().items():
        pub = ros.node.create_publisher(msg_type, topic, reliable(1000))
        assert ros.spin_until(lambda: pub.get_subscription_count() > 0, 30), topic
        start = {k: rejected(diag, f"{n}: {i}") for k, (n, i) in enumerate(COUNTED[topic])}
        sample = serialize_message(good if good is not None else msg_type())
        seeds = [serialize_message(v) for v in variants] + [sample]
        k = 0

        def send(payload):
            nonlocal k
            pub.publish(payload)
            k += 1
            if k % 10 == 0:
                ros.spin_for(0.005)

        for _ in range(CUT):  # a good or malformed sample cut short: never decodable
            s = rng.choice(seeds)
            send(s[:rng.randrange(4, len(s))] if len(s) > 5 else b"\x00\x01")
        for _ in range(RANDOM):  # random bytes after a CDR header
            send(b"\x00\x01\x00\x00" + rng.randbytes(rng.randrange(0, 600)))
        for _ in range(FLIPPED):  # good samples with bytes flipped
            s = bytearray(rng.choice(seeds))
            for _ in range(rng.randrange(1, 4)):
                i = rng.randrange(4, len(s)) if len(s) > 4 else 0
                s[i] ^= 1 << rng.randrange(8)
            send(bytes(s))
        for _ in range(REPEAT):
            for v in variants:
                send(v)
        send(sample[:len(sample) // 2])  # the last: undecodable
        sent[topic] = k
        for j, (node, inp) in enumerate(COUNTED[topic]):
            name = f"{node}: {inp}"

            def counted():
                d = diagnostics_of(diag, name)
                # Inputs that keep only the newest sample (subscan sets,
                # scenes) may see a sample replaced by the next before they
                # take it; the others count every one of the cut samples.
                least = CUT // 10 if topic in KEEP_NEWEST else CUT
                return d and "undecodable" in d["last_rejection"] and int(d["rejected"]) - start[j] >= least

            assert ros.spin_until(counted, 30), (topic, name, diagnostics_of(diag, name))
            d = diagnostics_of(diag, name)
            print(f"{topic}: {k} sent; {name}: {int(d['rejected']) - start[j]} rejected, accepted {d['accepted']} in all")
        ros.node.destroy_publisher(pub)
    assert sum(sent.values()) >= 8 * CUT
    check_survived(procs, pids, before)
    # The log is rationed: a flood is not a flood of warnings.
    log = procs.log("motion_coordinator")
    assert "more dropped since the last one logged" in log, log[-2000:]
    assert log.count("[WARN]") < 400, log.count("[WARN]")
    check_a_retrieval_clears(ros, logs)


def raw_targets():
    """Every node's own services and every action's goal requests: (the DDS
    request topic, its DDS type name, the request class, the (node,
    diagnostics input) that counts it, or None for ros2-client's parameter
    services, which log what they drop)."""
    from control_msgs.action import FollowJointTrajectory
    from rcl_interfaces.srv import GetParameters
    from retrieval_msgs.action import ExecuteGrasp, RetrieveObjects, ScanRegion
    from retrieval_msgs.srv import FitRangeImage, HandCommand, InjectFault, PlanGrasp, SetLaser

    def service(name, srv, counted):
        pkg = srv.__module__.split(".")[0]
        return (f"rq{name}Request", f"{pkg}::srv::dds_::{srv.__name__}_Request_", srv.Request, counted)

    def goal(name, action, counted):
        pkg = action.__module__.split(".")[0]
        return (f"rq{name}/_action/send_goalRequest", f"{pkg}::action::dds_::{action.__name__}_SendGoal_Request_",
                action.Impl.SendGoalService.Request, counted)

    return [
        service("/retrieval_planner/plan", PlanGrasp, ("retrieval_planner", "plan")),
        service("/segmentation/fit", FitRangeImage, ("segmentation", "fit")),
        service("/scene_sim/inject_fault", InjectFault, ("scene_sim", "inject_fault")),
        service("/hand/command", HandCommand, ("scene_sim", "hand/command")),
        service("/scanner/laser", SetLaser, ("scene_sim", "scanner/laser")),
        service("/gus/get_parameters", GetParameters, None),
        goal("/retrieve_objects", RetrieveObjects, ("motion_coordinator", "retrieve_objects")),
        goal("/execute_grasp", ExecuteGrasp, ("motion_coordinator", "execute_grasp")),
        goal("/scan_region", ScanRegion, ("image_coordinator", "scan_region")),
        goal("/hand_arm/follow_joint_trajectory", FollowJointTrajectory,
             ("scene_sim", "hand_arm/follow_joint_trajectory")),
        goal("/scanner_arm/follow_joint_trajectory", FollowJointTrajectory,
             ("scene_sim", "scanner_arm/follow_joint_trajectory")),
    ]


RAW_CUT, RAW_RANDOM, RAW_GOOD = 1200, 300, 50


def test_every_service_and_action_goal_survives_thousands_of_raw_samples_counts_them_and_serves_afterwards(
        procs, ros, tmp_path):
    """Raw bytes under the right type name from a plain DDS writer
    (`raw_writer`) into every request topic that rclpy cannot publish raw
    bytes to: requests cut short and random bytes too short to be any
    request, so none of them can be taken for a real request that would
    move an arm or fault the world. No node may crash; each node's own
    servers count the samples on /diagnostics; afterwards a parameter
    service answers at once and a retrieval clears the table. The
    parameter service also gets good requests from the raw writer, which
    has no response reader: before ros2-client 9 each held the server 10 s
    waiting for one."""
    import struct
    import subprocess

    from rcl_interfaces.srv import GetParameters
    from rclpy.serialization import serialize_message

    from conftest import BIN_DIR, REPO

    rng = random.Random(20261220)
    diag, logs, pids, before = cell_under_flood(procs, ros)
    env = dict(os.environ, ROS_DOMAIN_ID=str(procs.domain))
    for topic, dds_type, request, counted in raw_targets():
        good = serialize_message(request())
        body = len(good) - 4
        payloads = [good[:rng.randrange(0, len(good) - 3)] for _ in range(RAW_CUT)]
        # Random bytes shorter than the smallest request (less its padding).
        if body > 4:
            payloads += [good[:4] + rng.randbytes(rng.randrange(0, body - 3)) for _ in range(RAW_RANDOM)]
        if counted is None:
            # Good requests too, from a writer without a response reader:
            # answered at once (ros2-client 9), they do not hold the server.
            payloads += [serialize_message(request(names=["use_sim_time"]))] * RAW_GOOD
        path = tmp_path / f"{topic.replace('/', '_')}.bin"
        path.write_bytes(b"".join(struct.pack("<I", len(p)) + p for p in payloads))
        name = f"{counted[0]}: {counted[1]}" if counted else None
        start = rejected(diag, name) if counted else 0
        out = subprocess.run([str(BIN_DIR / "raw_writer"), "--topic", topic, "--type", dds_type, "--payloads", str(path)],
                             env=env, cwd=REPO, capture_output=True, text=True, timeout=120)
        assert out.returncode == 0 and out.stdout.startswith("written"), (topic, out.stdout, out.stderr)
        written = int(out.stdout.split()[1])
        assert written == len(payloads), (topic, written, len(payloads))
        if counted:
            def enough():
                d = diagnostics_of(diag, name)
                return d and "undecodable" in d["last_rejection"] and int(d["rejected"]) - start >= written // 2

            assert ros.spin_until(enough, 30), (topic, name, diagnostics_of(diag, name))

            def settled():  # no new rejection for a second
                n = rejected(diag, name)
                ros.spin_for(1.0)
                return rejected(diag, name) == n

            ros.spin_until(settled, 20)
            print(f"{topic}: {written} written; {name}: {rejected(diag, name) - start} rejected")
        else:
            print(f"{topic}: {written} written")
    check_survived(procs, pids, before)
    # A parameter service answers at once.
    client = ros.node.create_client(GetParameters, "/gus/get_parameters")
    assert client.wait_for_service(timeout_sec=10)
    reply = ros.wait_future(client.call_async(GetParameters.Request(names=["use_sim_time"])), 10)
    assert len(reply.values) == 1, reply
    check_a_retrieval_clears(ros, logs)
