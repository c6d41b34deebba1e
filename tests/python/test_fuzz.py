"""Every subscribed topic of every node fed thousands of malformed samples
while the cell is up: serialized samples cut short (never decodable), random
bytes under the right type, byte-flipped good samples, and structured
mutations of valid messages (NaN, infinities, negative and huge sizes,
empty arrays, wrong encodings, mismatched lengths). No node may crash or
grow without bound, `/diagnostics` must count the rejections of each input
with the last reason, and afterwards a retrieval must run as usual: every
input serves good messages again.

The inputs are the nodes' subscriptions of the README's architecture table
(the simulator subscribes to nothing a stand-in driver does not feed; its
services and every action's goals have their bad-request tests elsewhere:
test_arm_driver, test_scanning, test_retrieval, test_planner,
test_segmentation)."""
import math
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
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import serialize_message

    rng = random.Random(20261219)
    diag = []
    ros.node.create_subscription(DiagnosticArray, "/diagnostics", diag.append, reliable(500))
    logs = truth_log(ros)
    start_all(procs, "single")
    # Everyone up and the hand arm's state flowing before the flood.
    assert ros.spin_until(lambda: diagnostics_of(diag, "motion_coordinator: hand_arm/joint_states"), 60)
    pids = {n: p.pid for n, (p, _) in procs.procs.items()}
    before = {n: rss_kb(pid) for n, pid in pids.items()}
    sent = {}
    for topic, (msg_type, good, variants) in structured().items():
        pub = ros.node.create_publisher(msg_type, topic, reliable(1000))
        assert ros.spin_until(lambda: pub.get_subscription_count() > 0, 30), topic
        start = {k: int((diagnostics_of(diag, f"{n}: {i}") or {}).get("rejected", 0)) for k, (n, i) in enumerate(COUNTED[topic])}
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
    # No node died; memory stayed bounded.
    for n, (p, _) in procs.procs.items():
        assert p.poll() is None, (n, procs.log(n)[-3000:])
    after = {n: rss_kb(pid) for n, pid in pids.items()}
    for n in pids:
        print(f"{n}: resident {before[n] // 1024} MB before, {after[n] // 1024} MB after; "
              f"{procs.log(n).count('[WARN]')} warnings logged")
        assert after[n] < before[n] + 128 * 1024, (n, before[n], after[n])
    # The log is rationed: a flood is not a flood of warnings.
    log = procs.log("motion_coordinator")
    assert "more dropped since the last one logged" in log, log[-2000:]
    assert log.count("[WARN]") < 400, log.count("[WARN]")
    # And the cell still works: a retrieval clears the table.
    r = retrieve(ros)
    assert r.success and r.objects_removed == 1, r.message
    assert ros.spin_until(lambda: logs and logs[-1]["removed"] == [1], 10), logs[-1:]
