"""Active range sensing over DDS: the simulator, GUS and the image
coordinator as separate processes, driven from rclpy through the
scan_region action; bad goals are aborted with their reason."""
import math

import numpy as np
import pytest

from conftest import reliable

pytestmark = pytest.mark.timeout(240)


def start_scanning(procs, scene="single", time_scale="10.0"):
    procs.start("scene_sim", "--ros-args", "-p", f"scene_file:={scene}", "-p", f"time_scale:={time_scale}")
    procs.start("gus")
    procs.start("image_coordinator", "--ros-args", "-p", f"time_scale:={time_scale}")


def scan(ros, client, goal, timeout=180):
    handle = ros.wait_future(client.send_goal_async(goal), 30)
    assert handle.accepted
    return ros.wait_future(handle.get_result_async(), timeout).result


def test_scan_region_from_rclpy_returns_a_subscan_set_that_matches_the_scene(procs, ros):
    from rclpy.action import ActionClient
    from retrieval_msgs.action import ScanRegion
    from retrieval_msgs.msg import SubscanSet

    start_scanning(procs)
    sets = []
    ros.node.create_subscription(SubscanSet, "/subscan_sets", sets.append, reliable(1, transient=True))
    client = ActionClient(ros.node, ScanRegion, "/scan_region")
    assert ros.spin_until(client.server_is_ready, 60)
    feedback = []
    goal = ScanRegion.Goal(length_x=0.12, length_y=0.12, directions=1, scan_velocity=0.04)
    goal.world_from_region.orientation.w = 1.0
    handle = ros.wait_future(client.send_goal_async(goal, feedback_callback=lambda f: feedback.append(f.feedback)), 30)
    assert handle.accepted
    result = ros.wait_future(handle.get_result_async(), 180).result
    assert result.success, result.message
    assert result.subscans_completed == 2 and result.subscans_failed == 0
    assert ros.spin_until(lambda: sets, 30), "no subscan set arrived"
    s = sets[-1]
    assert s.set_id == result.set_id and len(s.subscans) == 2
    assert any(f.stage.startswith("scanning") for f in feedback)
    # The box of scene "single" (a3 = 0.03): its top is at 0.06 m.
    for sub in s.subscans:
        img = sub.range_image
        assert img.encoding == "32FC1" and img.width == 587
        assert sub.frames_received == sub.frames_expected == img.height
        assert sub.resolution_y == pytest.approx(0.04 / 60.0)
        h = np.frombuffer(bytes(img.data), dtype="<f4").reshape(img.height, img.width)
        valid = h[np.isfinite(h)]
        assert valid.size > 0.5 * h.size
        # Spurious speckle returns exist but are rare (segmentation's erosion removes them).
        assert np.count_nonzero((valid < -0.003) | (valid > 0.065)) < 0.001 * valid.size
        # Both strips see the whole top: 50 x 70 mm = 3500 mm^2; a pixel covers 0.23 x 0.667 mm.
        area = np.count_nonzero(np.abs(valid - 0.06) < 0.001) * 0.00023 * (0.04 / 60.0)
        assert 0.0028 < area < 0.0042, area


def test_impossible_scan_goals_are_aborted_with_their_reason(procs, ros):
    from rclpy.action import ActionClient
    from retrieval_msgs.action import ScanRegion

    start_scanning(procs)
    client = ActionClient(ros.node, ScanRegion, "/scan_region")
    assert ros.spin_until(client.server_is_ready, 60)
    neg = ScanRegion.Goal(length_x=-0.1, length_y=0.1)
    neg.world_from_region.orientation.w = 1.0
    r = scan(ros, client, neg)
    assert not r.success and "length_x" in r.message
    nan = ScanRegion.Goal(length_x=0.1, length_y=0.1)
    nan.world_from_region.position.x = math.nan
    r = scan(ros, client, nan)
    assert not r.success and "finite" in r.message
    far = ScanRegion.Goal(length_x=0.1, length_y=0.1)
    far.world_from_region.position.x = 1.5
    far.world_from_region.orientation.w = 1.0
    r = scan(ros, client, far)
    assert not r.success and "out of reach" in r.message, r.message
    dirs = ScanRegion.Goal(length_x=0.1, length_y=0.1, directions=3)
    dirs.world_from_region.orientation.w = 1.0
    r = scan(ros, client, dirs)
    assert not r.success and "directions" in r.message
    high = ScanRegion.Goal(length_x=0.1, length_y=0.1, imaging_height=0.5)
    high.world_from_region.orientation.w = 1.0
    r = scan(ros, client, high)
    assert not r.success and "imaging_height" in r.message, r.message
    # The node still serves a good goal afterwards, and says what it covered.
    ok = ScanRegion.Goal(length_x=0.05, length_y=0.05, directions=1)
    ok.world_from_region.orientation.w = 1.0
    r = scan(ros, client, ok)
    assert r.success, r.message
    assert abs(r.covered_height - 0.06) < 1e-9 and abs(r.imaging_top - 0.172) < 1e-9, r


def test_lost_frames_are_retried_and_reported_never_a_silent_hole(procs, ros):
    from rclpy.action import ActionClient
    from retrieval_msgs.action import ScanRegion

    procs.start("scene_sim", "--ros-args", "-p", "scene_file:=single", "-p", "time_scale:=10.0", "-p", "noise.frame_drop_probability:=1.0")
    procs.start("gus")
    procs.start("image_coordinator", "--ros-args", "-p", "time_scale:=10.0", "-p", "max_retries:=1")
    client = ActionClient(ros.node, ScanRegion, "/scan_region")
    assert ros.spin_until(client.server_is_ready, 60)
    goal = ScanRegion.Goal(length_x=0.05, length_y=0.05, directions=1)
    goal.world_from_region.orientation.w = 1.0
    r = scan(ros, client, goal)
    assert not r.success
    assert "failed after 1 retries" in r.message and "frames" in r.message, r.message
    assert r.subscans_failed == 1
    assert procs.log("image_coordinator").count("subscan 0: GUS assembled 0 of") == 2


def test_malformed_frames_and_triggers_are_dropped_with_reasons(procs, ros):
    from diagnostic_msgs.msg import DiagnosticArray
    from retrieval_msgs.msg import ScanTrigger, StripeFrame

    procs.start("gus")
    diag = []
    ros.node.create_subscription(DiagnosticArray, "/diagnostics", diag.append, reliable(50))
    trig = ros.node.create_publisher(ScanTrigger, "/scan_trigger", reliable(10))
    frames = ros.node.create_publisher(StripeFrame, "/stripe_frames", reliable(64))
    assert ros.spin_until(lambda: trig.get_subscription_count() > 0 and frames.get_subscription_count() > 0, 30)
    bad = ScanTrigger(command=ScanTrigger.START, set_id=1, resolution_x=0.00023, resolution_y=0.0006, columns=587, frames_expected=10)
    bad.world_from_image.position.x = math.nan
    trig.publish(bad)
    good = ScanTrigger(command=ScanTrigger.START, set_id=2, resolution_x=0.00023, resolution_y=0.0006, columns=587, frames_expected=10)
    good.world_from_image.orientation.w = 1.0
    ros.spin_for(0.5)
    trig.publish(good)
    ros.spin_for(0.5)
    wrong = StripeFrame(set_id=2, subscan_index=0, frame_index=0)
    wrong.image.width, wrong.image.height, wrong.image.encoding, wrong.image.step = 100, 10, "mono8", 100
    wrong.image.data = bytes(1000)
    wrong.world_from_scanner.orientation.w = 1.0
    frames.publish(wrong)
    short = StripeFrame(set_id=2, subscan_index=0, frame_index=1)
    short.image.width, short.image.height, short.image.encoding, short.image.step = 587, 272, "mono8", 587
    short.image.data = bytes(587 * 272 - 5)
    short.world_from_scanner.orientation.w = 1.0
    frames.publish(short)
    ros.spin_for(0.5)
    trig.publish(ScanTrigger(command=ScanTrigger.STOP, set_id=2))

    def rejected():
        for a in diag:
            for s in a.status:
                if s.name == "gus: stripe_frames":
                    kv = {k.key: k.value for k in s.values}
                    if kv.get("rejected") == "2":
                        return True
        return False

    assert ros.spin_until(rejected, 20)
    # The STOP closes the subscan after the late-frame grace.
    ros.spin_until(lambda: "subscan 2/0 (stopped)" in procs.log("gus"), 10)
    log = procs.log("gus")
    assert "world_from_image is not a finite pose" in log
    assert "the camera is 587 x 272 mono8" in log
    assert "data length" in log
    assert "subscan 2/0 (stopped): 0 of 10 frames" in log
