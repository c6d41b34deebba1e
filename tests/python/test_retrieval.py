"""The closed retrieval loop over real DDS, every node its own process:
scenes cleared with every graspable object removed and no true collision,
an ungraspable object left with its reason, a disturbance detected and
recovered from, and bad goals refused."""
import json
import math
import re
import time

import pytest

from conftest import reliable

pytestmark = pytest.mark.timeout(600)

FAST = "8.0"


def start_all(procs, scene, tmp_path=None, extra_mc=(), extra_sim=()):
    procs.start("scene_sim", "--ros-args", "-p", f"scene_file:={scene}", "-p", f"time_scale:={FAST}", *extra_sim)
    procs.start("gus")
    procs.start("image_coordinator", "--ros-args", "-p", f"time_scale:={FAST}")
    procs.start("segmentation")
    procs.start("retrieval_planner")
    args = ["--ros-args", "-p", f"time_scale:={FAST}", *extra_mc]
    if tmp_path is not None:
        args += ["-p", f"report_dir:={tmp_path}"]
    procs.start("motion_coordinator", *args)


def retrieve(ros, timeout=500, feedback=None):
    from rclpy.action import ActionClient
    from retrieval_msgs.action import RetrieveObjects

    client = ActionClient(ros.node, RetrieveObjects, "/retrieve_objects")
    assert ros.spin_until(client.server_is_ready, 60)
    goal = RetrieveObjects.Goal(max_attempts=8)  # zero size: the coordinator's default region
    handle = ros.wait_future(client.send_goal_async(goal, feedback_callback=feedback), 30)
    assert handle.accepted
    return ros.wait_future(handle.get_result_async(), timeout).result


def stages_and_notes():
    """The retrieval's feedback stages and messages as they come, and the callback that collects them."""
    stages, notes = [], []

    def feedback(f):
        stages.append(f.feedback.stage)
        notes.append(f.feedback.message)

    return stages, notes, feedback


def truth_log(ros):
    from std_msgs.msg import String

    logs = []
    ros.node.create_subscription(String, "/scene_sim/truth_log", lambda m: logs.append(json.loads(m.data)), reliable(1, transient=True))
    return logs


@pytest.mark.parametrize("world", ["physical", "geometric"])
@pytest.mark.parametrize("scene,count", [("single", 1), ("three_separated", 3), ("tall_thin", 2)])
def test_scenes_are_cleared_without_true_collisions(procs, ros, tmp_path, scene, count, world):
    logs = truth_log(ros)  # subscribed before the nodes start: matched as they come up
    start_all(procs, scene, tmp_path, extra_sim=("-p", f"physics.enabled:={str(world == 'physical').lower()}"))
    stages = []
    r = retrieve(ros, feedback=lambda f: stages.append(f.feedback.stage))
    assert r.success, r.message
    assert r.objects_removed == count, r
    assert list(r.left_object_ids) == []
    # Least commitment: after each success the scene carries over; the only
    # rescans are the one that finds the carried-over (empty) scene clear and,
    # for tops more than 10 mm above the 60 mm the default stripes cover (the
    # 80 mm box, the 150 mm bottle), the look covering them.
    higher = 1 if scene in ("three_separated", "tall_thin") else 0
    assert ("looking higher" in stages) == bool(higher), stages
    assert r.anomalies == 0 and r.rescans == 1 + higher, r
    ros.spin_until(lambda: logs and len(logs[-1]["removed"]) == count, 10)
    assert sorted(logs[-1]["removed"]) == list(range(1, count + 1))
    assert logs[-1]["collisions"] == [], logs[-1]
    assert logs[-1]["objects"] == []
    assert {"scanning", "planning", "executing"} <= set(stages)
    report = (tmp_path / "report.md").read_text()
    assert f"| {count} |" in report and "succeeded" in report
    # No node warned: every service request (Rust clients' too) carried the
    # identity a server answers, every response found its client.
    for name in ("scene_sim", "gus", "image_coordinator", "segmentation", "retrieval_planner", "motion_coordinator"):
        warnings = [l for l in procs.log(name).splitlines() if "[WARN]" in l or "[ERROR]" in l]
        assert warnings == [], (name, warnings[:5])


def test_with_rescan_after_success_every_retrieval_is_followed_by_a_scan(procs, ros):
    start_all(procs, "three_separated", extra_mc=("-p", "rescan_after_success:=true"))
    r = retrieve(ros)
    assert r.success, r.message
    assert r.objects_removed == 3 and r.attempts == 3, r
    # One more: the look covering the 80 mm box's top.
    assert r.rescans == 4 and r.anomalies == 0, r


def test_an_object_too_large_for_the_hand_is_left_with_the_reason(procs, ros):
    logs = truth_log(ros)
    start_all(procs, "too_large")
    r = retrieve(ros)
    assert r.success, r.message
    assert r.objects_removed == 1
    assert len(r.left_object_ids) == 1
    assert "too large" in r.left_reasons[0]
    ros.spin_until(lambda: logs and logs[-1]["removed"] == [2], 10)
    assert logs[-1]["removed"] == [2] and logs[-1]["collisions"] == []


def test_objects_cut_off_by_the_region_are_looked_at_again_and_nothing_is_left_unsaid(procs, ros, tmp_path):
    """Scene "edge": a can and a box across the default region's edge, a crate
    too large for the hand half outside it, and a 10 mm cube below the area
    cut. The region grows until the cut objects are seen whole; the can and
    the box are taken, the crate is never touched, and the cube is reported."""
    logs = truth_log(ros)
    start_all(procs, "edge", tmp_path)
    stages, notes, feedback = stages_and_notes()
    r = retrieve(ros, feedback=feedback)
    assert r.success, r.message
    assert "looking again" in stages, stages
    assert any("reach the edge" in n for n in notes), notes
    ros.spin_until(lambda: logs and len(logs[-1]["removed"]) == 2, 10)
    assert sorted(logs[-1]["removed"]) == [1, 2], logs[-1]
    assert logs[-1]["collisions"] == [], logs[-1]
    # Not "clear": the crate and the cube are still on the table, and said so.
    assert r.message != "the region is clear", r.message
    assert any("too small to grasp" in w for w in r.left_reasons), list(r.left_reasons)
    assert len(r.left_reasons) == len(r.left_object_ids) and len(set(r.left_object_ids) - {0}) == len([i for i in r.left_object_ids if i]), r
    report = (tmp_path / "report.md").read_text()
    assert "## Looking again" in report and "too small to grasp" in report


def test_tops_above_the_imaging_volume_are_looked_at_from_higher_and_retrieved(procs, ros, tmp_path):
    """Scene "above_the_volume": a bottle 178 mm tall, above the 172 mm
    imaging volume (the default scan sees no top, only its rim at the
    volume's edge), a rod 164 mm tall whose top falls between the default
    stripes, and a box. The first scan's highest surface reaches the volume's
    top, so the region is scanned again with a raised layer of subscans;
    then all three are seen whole and taken, touching nothing else."""
    logs = truth_log(ros)
    start_all(procs, "above_the_volume", tmp_path)
    stages, notes, feedback = stages_and_notes()
    r = retrieve(ros, feedback=feedback)
    assert r.success, r.message
    assert "looking higher" in stages, stages
    assert any("at the imaging volume's top" in n and "covering 222 mm" in n for n in notes), notes
    ros.spin_until(lambda: logs and len(logs[-1]["removed"]) == 3, 10)
    assert sorted(logs[-1]["removed"]) == [1, 2, 3], logs[-1]
    assert logs[-1]["collisions"] == [], logs[-1]
    assert r.message == "the region is clear", r.message
    report = (tmp_path / "report.md").read_text()
    # One look higher: the later scans keep the raised layer.
    assert "## Looking again" in report and report.count("looking again covering") == 1, report
    assert "looking again covering 222 mm" in report


def test_a_plan_out_of_the_arms_reach_is_no_attempt_and_is_planned_again_from_the_top(procs, ros, tmp_path):
    """Scene "lateral_out_of_reach" (tall benchmark seed 8300): the planner
    offers a lateral approach whose first line the hand arm cannot follow
    within its joint limits. The coordinator solves every plan's motions
    before the attempt: that plan moves nothing, counts as no attempt, is
    reported as out of reach, and the object is planned again from the same
    scene with its top grasps; all seven are taken, touching nothing else."""
    logs = truth_log(ros)
    start_all(procs, "lateral_out_of_reach", tmp_path)
    stages, notes, feedback = stages_and_notes()
    r = retrieve(ros, feedback=feedback)
    assert r.success, r.message
    assert r.message == "the region is clear", r.message
    refused = [n for n in notes if "out of reach" in n]
    assert refused and all("lateral" in n and "planning it again from the top" in n for n in refused), notes
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["out_of_reach"] == refused, report["out_of_reach"]
    outcomes = [a["outcome"] for a in report["attempts"]]
    assert "unreachable" not in outcomes, outcomes
    assert r.attempts == len(outcomes) == 7 and r.objects_removed == 7, (r, outcomes)
    # The refused object was then taken from the top.
    first = re.match(r"not attempted: object (\d+) of scene", refused[0]).group(1)
    assert any(str(a["object_id"]) == first and a["grasp"].endswith("top") and a["outcome"] == "succeeded"
               for a in report["attempts"]), report["attempts"]
    assert "## Plans out of the hand arm's reach (not attempted)" in (tmp_path / "report.md").read_text()
    ros.spin_until(lambda: logs and len(logs[-1]["removed"]) == 7, 10)
    assert sorted(logs[-1]["removed"]) == list(range(1, 8)), logs[-1]
    assert logs[-1]["collisions"] == [], logs[-1]


def test_a_disturbance_mid_task_is_detected_rescanned_and_recovered(procs, ros):
    """The target is moved away after the scan: the hand closes on nothing,
    backs off, and the loop rescans and still clears the table."""
    from retrieval_msgs.srv import InjectFault
    from retrieval_msgs.action import RetrieveObjects

    logs = truth_log(ros)
    start_all(procs, "single")
    fault = ros.node.create_client(InjectFault, "/scene_sim/inject_fault")
    assert fault.wait_for_service(timeout_sec=30)
    stages = []
    moved = []

    def on_feedback(f):
        stages.append(f.feedback.stage)
        if f.feedback.stage == "executing" and not moved:
            req = InjectFault.Request(kind=InjectFault.Request.MOVE_OBJECT, object_id=1)
            req.pose.position.x, req.pose.position.y = 0.08, 0.08
            req.pose.orientation.w = 1.0
            moved.append(fault.call_async(req))

    r = retrieve(ros, feedback=on_feedback)
    assert moved and moved[0].done() and moved[0].result().success
    assert r.success, r.message
    assert r.anomalies >= 1 and r.rescans >= 1, r
    assert r.objects_removed == 1
    assert "recovering" in stages
    ros.spin_until(lambda: logs and logs[-1]["removed"] == [1], 10)
    assert logs[-1]["removed"] == [1]


def test_bad_goals_are_refused_with_a_reason(procs, ros):
    from rclpy.action import ActionClient
    from retrieval_msgs.action import ExecuteGrasp, RetrieveObjects
    from retrieval_msgs.msg import GraspPlan

    start_all(procs, "single")
    client = ActionClient(ros.node, RetrieveObjects, "/retrieve_objects")
    assert ros.spin_until(client.server_is_ready, 60)
    bad = RetrieveObjects.Goal(length_x=-1.0, length_y=0.2)
    bad.world_from_region.orientation.w = 1.0
    h = ros.wait_future(client.send_goal_async(bad), 30)
    r = ros.wait_future(h.get_result_async(), 60).result
    assert not r.success and "positive size" in r.message
    exe = ActionClient(ros.node, ExecuteGrasp, "/execute_grasp")
    assert ros.spin_until(exe.server_is_ready, 60)
    plan = GraspPlan(graspable=True)
    plan.grasp_pose.position.x = math.nan
    plan.preshape.aperture = 0.05
    h = ros.wait_future(exe.send_goal_async(ExecuteGrasp.Goal(plan=plan)), 30)
    r = ros.wait_future(h.get_result_async(), 60).result
    assert not r.success and r.outcome == ExecuteGrasp.Result.OUTCOME_REJECTED and "grasp_pose" in r.message
    far = GraspPlan(graspable=True)
    far.preshape.aperture = 0.05
    for pose in (far.pre_grasp_pose, far.grasp_pose, far.lift_pose):
        pose.position.x, pose.position.z = 1.5, 0.3
        pose.orientation.x = 1.0
    h = ros.wait_future(exe.send_goal_async(ExecuteGrasp.Goal(plan=far)), 30)
    r = ros.wait_future(h.get_result_async(), 60).result
    assert r.outcome == ExecuteGrasp.Result.OUTCOME_UNREACHABLE and "out of reach" in r.message


def test_the_interlock_keeps_one_arm_out_of_the_workspace_at_a_time(procs, ros):
    """No scan while the hand is out, no hand motion while the scanner is out:
    the arms' drivers refuse the trajectory, and the scan says why."""
    from control_msgs.action import FollowJointTrajectory
    from rclpy.action import ActionClient
    from retrieval_msgs.action import ScanRegion
    from test_arm_driver import Arms

    procs.start("scene_sim", "--ros-args", "-p", "scene_file:=single", "-p", f"time_scale:={FAST}")
    procs.start("gus")
    procs.start("image_coordinator", "--ros-args", "-p", f"time_scale:={FAST}", "-p", "max_retries:=0")
    arms = Arms(ros)
    scan = ActionClient(ros.node, ScanRegion, "/scan_region")
    assert ros.spin_until(scan.server_is_ready, 60)
    home = {arm: arms.joints(arm) for arm in ("hand", "scanner")}

    def out(arm):
        q = home[arm]
        return arms.follow(arm, list(q), [(1.0, [v + 0.1 for v in q.values()], None)])[1]

    def back(arm):
        q = home[arm]
        return arms.follow(arm, list(q), [(1.0, list(q.values()), None)])[1]

    def run(goal):
        h = ros.wait_future(scan.send_goal_async(goal), 30)
        return ros.wait_future(h.get_result_async(), 120).result

    assert out("hand").error_code == 0, "the hand goes out"
    region = ScanRegion.Goal(length_x=0.05, length_y=0.05, directions=1)
    region.world_from_region.orientation.w = 1.0
    r = run(region)
    assert not r.success and "interlock: the hand arm is out of its safe position" in r.message, r.message
    assert back("hand").error_code == 0
    assert run(region).success, "with the hand home the scan runs"
    assert out("scanner").error_code == 0, "the scanner goes out"
    r = out("hand")
    assert r.error_code == FollowJointTrajectory.Result.INVALID_GOAL, r.error_string
    assert "interlock: the scanner arm is out of its safe position" in r.error_string
    assert back("scanner").error_code == 0
    assert out("hand").error_code == 0


def test_a_retrieval_that_finds_the_hand_away_from_its_safe_position_brings_it_back_first(procs, ros):
    """As a coordinator started again after dying mid-motion finds it: the
    hand arm at rest out in the cell. The scanner may not move until the hand
    is home (the interlock), so the goal first brings the hand up, to the
    drop-off (releasing whatever it might hold) and home, then retrieves."""
    from test_arm_driver import Arms

    start_all(procs, "single")
    logs = truth_log(ros)
    arms = Arms(ros)
    home = arms.joints("hand")
    away = [v + 0.15 for v in home.values()]
    assert arms.follow("hand", list(home), [(1.0, away, None)])[1].error_code == 0
    stages = []
    r = retrieve(ros, feedback=lambda f: stages.append(f.feedback.stage))
    assert r.success and r.objects_removed == 1, r.message
    assert stages[0] == "recovering", stages[:5]
    log = procs.log("motion_coordinator")
    assert "found at rest away from its safe position" in log, log[-3000:]
    assert "back to the safe position" in log, log[-3000:]
    assert ros.spin_until(lambda: logs and len(logs[-1]["removed"]) == 1, 10), logs[-1:]
    assert logs[-1]["collisions"] == [], logs[-1]


def test_a_planner_killed_mid_task_and_restarted_resumes_from_a_rescan(procs, ros):
    import signal

    start_all(procs, "three_separated")
    killed = []

    def on_feedback(f):
        if f.feedback.stage == "scanning" and f.feedback.attempts >= 1 and not killed:
            procs.stop("retrieval_planner", sig=signal.SIGKILL)
            killed.append(time.monotonic())

    from rclpy.action import ActionClient
    from retrieval_msgs.action import RetrieveObjects

    client = ActionClient(ros.node, RetrieveObjects, "/retrieve_objects")
    assert ros.spin_until(client.server_is_ready, 60)
    handle = ros.wait_future(client.send_goal_async(RetrieveObjects.Goal(max_attempts=10), feedback_callback=on_feedback), 30)
    result = handle.get_result_async()
    assert ros.spin_until(lambda: killed, 200), "never got to a second scan"
    # Down for longer than the coordinator waits for an answer: it must rescan.
    ros.spin_until(lambda: time.monotonic() - killed[0] > 40, 45)
    procs.start("retrieval_planner")
    r = ros.wait_future(result, 400).result
    assert r.success, r.message
    assert r.objects_removed == 3
    assert "the planner does not answer; rescanning" in procs.log("motion_coordinator")


def test_a_goal_in_flight_is_aborted_with_its_reason_when_the_coordinator_is_stopped(procs, ros):
    import signal

    from action_msgs.msg import GoalStatus
    from rclpy.action import ActionClient
    from retrieval_msgs.action import RetrieveObjects

    start_all(procs, "three_separated")
    stopped = []

    def on_feedback(f):
        # Mid-task: the first grasp is under way.
        if f.feedback.stage == "executing" and not stopped:
            procs.procs["motion_coordinator"][0].send_signal(signal.SIGINT)
            stopped.append(time.monotonic())

    client = ActionClient(ros.node, RetrieveObjects, "/retrieve_objects")
    assert ros.spin_until(client.server_is_ready, 60)
    handle = ros.wait_future(client.send_goal_async(RetrieveObjects.Goal(max_attempts=10), feedback_callback=on_feedback), 30)
    assert handle.accepted
    result = handle.get_result_async()
    assert ros.spin_until(lambda: stopped, 200), "never got to a grasp"
    # The client learns of it at once, not never.
    r = ros.wait_future(result, 15)
    assert r.status == GoalStatus.STATUS_ABORTED, r.status
    assert not r.result.success
    assert "the motion coordinator was stopped while the goal ran" in r.result.message, r.result.message
    assert procs.procs["motion_coordinator"][0].wait(10) == 0


def test_a_free_move_through_the_scene_goes_over_it_or_is_refused_before_the_arm_moves(procs, ros):
    """The coordinator screens a grasp's free moves against the scene it is
    given (`screen_motions`): the planner's grasp of a small box at the
    table's centre, with a wall of the scene between the hand arm's safe
    position and the box (published as segmentation would): a wall the arm
    can reach over is gone over; one too tall to pass refuses the grasp
    with what would strike it, before the arm moves."""
    from rclpy.action import ActionClient
    from retrieval_msgs.action import ExecuteGrasp
    from retrieval_msgs.msg import SceneObjects
    from retrieval_msgs.srv import PlanGrasp
    from test_arm_driver import Arms
    from test_planner import obj

    procs.start("scene_sim", "--ros-args", "-p", "scene_file:=single", "-p", f"time_scale:={FAST}")
    procs.start("retrieval_planner")
    procs.start("motion_coordinator", "--ros-args", "-p", f"time_scale:={FAST}")
    arms = Arms(ros)
    scenes = ros.node.create_publisher(SceneObjects, "/scene_objects", reliable(5))
    exe = ActionClient(ros.node, ExecuteGrasp, "/execute_grasp")
    planner = ros.node.create_client(PlanGrasp, "/retrieval_planner/plan")
    assert ros.spin_until(exe.server_is_ready, 60)

    def run(set_id, height):
        box = obj(1, 0.0, 0.0, (0.02, 0.02, 0.03))
        resp = ros.call(planner, PlanGrasp.Request(scene=SceneObjects(set_id=set_id, objects=[box])), timeout=30)
        assert resp.success and resp.plan.graspable, resp.message
        # Across the table between the safe position (y -0.25) and the box, 2 cm thick.
        wall = obj(2, 0.0, -0.12, (0.3, 0.01, height / 2))
        scene = SceneObjects(set_id=set_id, objects=[box, wall])
        for _ in range(20):  # until the coordinator has it (reliable, volatile)
            scenes.publish(scene)
            ros.spin_for(0.05)
        h = ros.wait_future(exe.send_goal_async(ExecuteGrasp.Goal(plan=resp.plan)), 30)
        return ros.wait_future(h.get_result_async(), 120).result

    assert ros.spin_until(lambda: arms.states["hand"], 30)
    home = list(arms.joints("hand").values())
    r = run(71, 0.8)
    assert r.outcome != ExecuteGrasp.Result.OUTCOME_SUCCEEDED, r.message
    assert "not clear of the scene" in r.message and "object 2" in r.message, r.message
    now = list(arms.joints("hand").values())
    assert max(abs(a - b) for a, b in zip(now, home)) < 1e-3, (home, now)
    # A wall the hand can pass over: the move goes over it (the box is not
    # in the simulated world: the grasp then closes on nothing).
    run(72, 0.3)
    log = procs.log("motion_coordinator")
    assert "would strike object 2" in log and "going over the scene at" in log, log[-3000:]


@pytest.mark.parametrize("pushes", [True, False])
def test_a_boxed_in_block_is_freed_by_a_push_and_retrieved_touching_nothing_by_accident(procs, ros, tmp_path, pushes):
    """Scene "boxed_in" (physical world): a square block touching two crates
    too large for the hand, no grasp of the block clear of them. The planner proposes a
    push (a crate pushed away, square on its face); the coordinator executes
    it, scans again and takes the block. The truth's only contacts are the
    push's own (intended) ones, and the crate moved as far as planned. With
    pushes disabled the block is left, boxed in, with the reason."""
    logs = truth_log(ros)
    procs.start("scene_sim", "--ros-args", "-p", "scene_file:=boxed_in", "-p", f"time_scale:={FAST}")
    procs.start("gus")
    procs.start("image_coordinator", "--ros-args", "-p", f"time_scale:={FAST}")
    procs.start("segmentation")
    procs.start("retrieval_planner", "--ros-args", "-p", f"push.enabled:={str(pushes).lower()}")
    # On the simulator's clock (as the launcher runs the cell): the pushes'
    # windows and the truth's contacts in one time.
    procs.start("motion_coordinator", "--ros-args", "-p", "use_sim_time:=true", "-p", f"report_dir:={tmp_path}")
    stages = []
    r = retrieve(ros, feedback=lambda f: stages.append((f.feedback.stage, f.feedback.message)))
    assert r.success, r.message
    report = json.loads((tmp_path / "report.json").read_text())
    ros.spin_until(lambda: logs and len(logs[-1]["objects"]) == 3 - r.objects_removed, 10)
    truth = logs[-1]
    reasons = dict(zip(r.left_object_ids, r.left_reasons))
    if not pushes:
        assert r.pushes == 0 and r.objects_removed == 0, r
        assert any("finger boxes collide" in why for why in reasons.values()), reasons
        assert truth["collisions"] == [] and truth["moved"] == [], truth
        return
    assert 1 <= r.pushes <= 2, r
    assert r.objects_removed == 1 and truth["removed"] == [1], (r, truth)
    assert len(r.left_object_ids) == 2 and all("too large" in why for why in reasons.values()), reasons
    assert any(stage == "pushing" and "push of object" in message for stage, message in stages), stages
    pushed = report["pushes"]
    assert len(pushed) == r.pushes and all(p["outcome"] == "succeeded" for p in pushed), pushed
    # Every contact of the robot is a push's, on the pushed crate, within its window.
    assert report["true_collisions"] == [], report["true_collisions"]
    assert report["push_contacts"], report
    crates = {p["object_id"] for p in pushed}
    for e in truth["collisions"]:
        assert e["during"] == "trajectory" and e["episodes"], e
        for a, b in e["episodes"]:
            assert any(p["window"][0] <= a and b <= p["window"][1] for p in pushed), (e, pushed)
    # A crate pushed (the truth's ids are the scene file's: the crates are 2
    # and 3), moved as far as planned; whatever else moved is what the push
    # pushed along (the block, when the crate's way meets it), never more
    # than the distance; nothing tilted.
    assert len(crates) >= 1
    moved_by_pushes = {i for p in pushed for i in [p["true_object_id"], *p["true_along_ids"]]}
    assert {m["object"] for m in truth["moved"]} <= moved_by_pushes, (truth["moved"], pushed)
    for p in pushed:
        assert p["true_object_id"] in (2, 3), p
        lead = [m for m in truth["moved"]
                if m["object"] == p["true_object_id"] and p["window"][0] <= m["at"] <= p["window"][1] + 0.5]
        assert len(lead) == 1 and abs(lead[0]["distance"] - p["distance"]) < 0.01, (lead, p)
    for m in truth["moved"]:
        assert m["tilt"] < 0.05 and m["distance"] < max(p["distance"] for p in pushed) + 0.01, m
    assert truth["toppled"] == [] and truth["fell_off"] == [], truth
