"""The retrieval planner over DDS from rclpy: the ~/plan service on a
replayed scene, a scene published on scene_objects, and bad input."""
import math

import pytest

from conftest import reliable

pytestmark = pytest.mark.timeout(120)


def obj(id_, x, y, a, e=(0.1, 1.0)):
    from retrieval_msgs.msg import SceneObject

    o = SceneObject(id=id_, status=SceneObject.STATUS_FITTED, x=x, y=y, z=a[2], a1=a[0], a2=a[1], a3=a[2], e1=e[0], e2=e[1], fit_quality=0.95)
    o.bbox_min.x, o.bbox_min.y, o.bbox_min.z = x - a[0], y - a[1], 0.0
    o.bbox_max.x, o.bbox_max.y, o.bbox_max.z = x + a[0], y + a[1], 2 * a[2]
    return o


def tall_thin():
    from retrieval_msgs.msg import SceneObjects

    return SceneObjects(set_id=7, objects=[obj(1, 0.0, 0.0, (0.018, 0.018, 0.075)), obj(2, 0.09, 0.06, (0.02, 0.025, 0.02), (0.1, 0.1))])


def test_plan_service_from_rclpy_plans_the_lateral_grasp_and_refuses_bad_scenes(procs, ros, tmp_path):
    from retrieval_msgs.msg import GraspPlan
    from retrieval_msgs.srv import PlanGrasp

    procs.start("retrieval_planner", "--ros-args", "-p", f"figure_dir:={tmp_path}")
    client = ros.node.create_client(PlanGrasp, "/retrieval_planner/plan")
    resp = ros.call(client, PlanGrasp.Request(scene=tall_thin()), timeout=30)
    assert resp.success, resp.message
    p = resp.plan
    assert p.graspable and p.object_id == 1 and p.set_id == 7
    assert p.approach == GraspPlan.APPROACH_LATERAL and p.grasp_type == GraspPlan.GRASP_CYLINDRICAL
    assert p.transport_height == pytest.approx(0.41)
    assert p.preshape.closing_width == pytest.approx(0.036)
    figures = sorted(tmp_path.glob("plan_7_*.png"))
    assert figures and figures[0].read_bytes()[:4] == b"\x89PNG", "the figure of the plan"
    # Duplicate ids: the request is refused with the reason.
    dup = tall_thin()
    dup.objects[1].id = 1
    resp = ros.call(client, PlanGrasp.Request(scene=dup))
    assert not resp.success and "duplicate object id 1" in resp.message
    # A NaN object is marked ungraspable with its reason; the other is planned.
    bad = tall_thin()
    bad.objects[0].a1 = math.nan
    resp = ros.call(client, PlanGrasp.Request(scene=bad))
    assert resp.success and resp.plan.object_id == 2
    assert any(r.object_id == 1 and "non-finite" in r.reason for r in resp.plan.rejected)
    # Nothing graspable is an answer, with reasons.
    from retrieval_msgs.msg import SceneObjects

    big = SceneObjects(objects=[obj(5, 0.0, 0.0, (0.08, 0.09, 0.04), (0.1, 0.1))])
    resp = ros.call(client, PlanGrasp.Request(scene=big))
    assert resp.success and not resp.plan.graspable
    assert "too large" in resp.plan.rejected[0].reason


def test_a_scene_on_the_topic_gives_a_plan_and_markers(procs, ros):
    from retrieval_msgs.msg import GraspPlan, SceneObjects
    from visualization_msgs.msg import MarkerArray

    procs.start("retrieval_planner")
    plans, marks = [], []
    ros.node.create_subscription(GraspPlan, "/grasp_plan", plans.append, reliable(1, transient=True))
    ros.node.create_subscription(MarkerArray, "/retrieval_planner/markers", marks.append, reliable(1, transient=True))
    pub = ros.node.create_publisher(SceneObjects, "/scene_objects", reliable(1, transient=True))

    def published():
        pub.publish(tall_thin())
        return plans and marks

    assert ros.spin_until(published, 30, step=0.5)
    assert plans[-1].object_id == 1 and plans[-1].set_id == 7
    namespaces = {m.ns for m in marks[-1].markers}
    assert {"hulls", "approach"} <= namespaces
