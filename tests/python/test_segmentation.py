"""Segmentation over DDS from rclpy: a replayed range image through the
~/fit service, bad images refused with their reasons, and the scanned scene
of the simulator segmented and compared with its ground truth."""
import math

import numpy as np
import pytest

from conftest import reliable

pytestmark = pytest.mark.timeout(240)


def box_image(res_x=0.00023, res_y=0.0005):
    """A 120 x 100 mm range image of a 40 x 60 x 30 mm box at its centre."""
    w, h = int(0.12 / res_x), int(0.10 / res_y)
    u = (np.arange(w) + 0.5) * res_x - 0.06
    v = np.arange(h) * res_y - 0.05
    img = np.zeros((h, w), dtype="<f4")
    img[np.ix_(np.abs(v) <= 0.03, np.abs(u) <= 0.02)] = 0.03
    img[:, :5] = np.nan  # a strip without returns
    return img


def fit_request(img, res_x=0.00023, res_y=0.0005):
    from retrieval_msgs.srv import FitRangeImage

    req = FitRangeImage.Request(resolution_x=res_x, resolution_y=res_y, support_plane_z=0.0)
    req.range_image.height, req.range_image.width = img.shape
    req.range_image.encoding = "32FC1"
    req.range_image.step = img.shape[1] * 4
    req.range_image.data = img.tobytes()
    req.world_from_image.position.x, req.world_from_image.position.y = -0.06, -0.05
    req.world_from_image.orientation.w = 1.0
    return req


def test_fit_service_recovers_a_replayed_box_and_refuses_bad_images(procs, ros):
    from retrieval_msgs.msg import SceneObject
    from retrieval_msgs.srv import FitRangeImage

    procs.start("segmentation")
    client = ros.node.create_client(FitRangeImage, "/segmentation/fit")
    resp = ros.call(client, fit_request(box_image()), timeout=30)
    assert resp.success, resp.message
    objs = resp.scene.objects
    assert len(objs) == 1 and objs[0].status == SceneObject.STATUS_FITTED, (resp.message, objs)
    o = objs[0]
    assert abs(o.x) < 1e-3 and abs(o.y) < 1e-3 and o.z == pytest.approx(0.015, abs=1e-3)
    assert sorted([o.a1, o.a2]) == pytest.approx([0.02, 0.03], abs=1.5e-3)
    assert o.a3 == pytest.approx(0.015, abs=1e-3)
    assert o.e1 < 0.4 and o.e2 < 0.4, "a box is square"
    # Bad input: all NaN, a short buffer, a NaN resolution, an empty image.
    nan = fit_request(np.full((50, 60), np.nan, dtype="<f4"))
    r = ros.call(client, nan)
    assert not r.success and "all NaN" in r.message
    short = fit_request(box_image())
    short.range_image.data = short.range_image.data[:-3]
    r = ros.call(client, short)
    assert not r.success and "data length" in r.message
    bad_res = fit_request(box_image(), res_x=math.nan)
    r = ros.call(client, bad_res)
    assert not r.success and "resolution_x" in r.message
    flat = fit_request(np.zeros((100, 100), dtype="<f4"))
    r = ros.call(client, flat)
    assert r.success and len(r.scene.objects) == 0, "an empty table has no objects"
    # Still serving.
    assert ros.call(client, fit_request(box_image())).success


def test_scanned_scene_is_segmented_and_matches_the_ground_truth(procs, ros, tmp_path):
    from rclpy.action import ActionClient
    from retrieval_msgs.action import ScanRegion
    from retrieval_msgs.msg import SceneObjects

    procs.start("scene_sim", "--ros-args", "-p", "scene_file:=three_separated", "-p", "time_scale:=10.0")
    procs.start("gus")
    procs.start("image_coordinator", "--ros-args", "-p", "time_scale:=10.0")
    procs.start("segmentation", "--ros-args", "-p", f"figure_dir:={tmp_path}")
    scenes, truth = [], []
    ros.node.create_subscription(SceneObjects, "/scene_objects", scenes.append, reliable(1, transient=True))
    ros.node.create_subscription(SceneObjects, "/scene_sim/ground_truth", truth.append, reliable(1, transient=True))
    client = ActionClient(ros.node, ScanRegion, "/scan_region")
    assert ros.spin_until(client.server_is_ready, 60)
    goal = ScanRegion.Goal(length_x=0.26, length_y=0.26, directions=2)
    goal.world_from_region.orientation.w = 1.0
    handle = ros.wait_future(client.send_goal_async(goal), 30)
    result = ros.wait_future(handle.get_result_async(), 200).result
    assert result.success, result.message
    assert ros.spin_until(lambda: scenes and truth, 60), "no scene"
    got, want = scenes[-1], truth[-1]
    assert got.set_id == result.set_id
    assert len(got.objects) == 3
    for t in want.objects:
        near = min(got.objects, key=lambda o: math.hypot(o.x - t.x, o.y - t.y))
        assert math.hypot(near.x - t.x, near.y - t.y) < 0.003
        assert abs(near.z - t.z) < 0.003
        assert sorted([near.a1, near.a2, near.a3]) == pytest.approx(sorted([t.a1, t.a2, t.a3]), abs=0.003)
    assert (tmp_path / f"merged_range_image_{result.set_id}.png").stat().st_size > 1000
    assert (tmp_path / f"superquadrics_{result.set_id}.png").stat().st_size > 1000
