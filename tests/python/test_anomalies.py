"""Every anomaly kind of the paper's motion coordinator, end to end: each
injected into the simulated world (`/scene_sim/inject_fault`) at the moment
of a retrieval where it matters, read from the retrieval's feedback (the
motion's phases: "cylindrical, top: lift"), and the recovery asserted: the
tactile sensors feel it, the hand backs off, the loop rescans and still
clears the table.

- unexpected contact: the target shifted under the descending fingers;
- lost contact during the lift and during the transport: the held object
  taken out of the hand and put back on the table;
- closing at the wrong width: the target swapped for a thinner object
  after the scan;
- an object added mid-task: retrieved after the next scan;
- tactile noise: below the contact threshold it changes nothing; far above
  it, a false contact is backed off from like a true one.

The world is the physical one (the simulator's default)."""
import pytest

from conftest import reliable

from test_retrieval import retrieve, start_all, truth_log

pytestmark = pytest.mark.timeout(600)


class Injector:
    """Calls `/scene_sim/inject_fault` once, from a feedback callback, when
    `when(feedback)` first holds."""

    def __init__(self, ros, when, *requests):
        from retrieval_msgs.srv import InjectFault

        self.client = ros.node.create_client(InjectFault, "/scene_sim/inject_fault")
        assert self.client.wait_for_service(timeout_sec=30)
        self.when, self.requests, self.calls, self.feedback = when, list(requests), [], []

    def __call__(self, f):
        fb = f.feedback
        self.feedback.append((fb.stage, fb.message))
        if not self.calls and self.when(fb):
            self.calls = [self.client.call_async(r) for r in self.requests]

    def check(self):
        assert self.calls, f"never injected; feedback: {self.feedback[-12:]}"
        for c in self.calls:
            assert c.done() and c.result().success, c.result()

    def recovering(self):
        """The messages of the "recovering" feedback (each attempt's outcome)."""
        return [m for s, m in self.feedback if s == "recovering"]


def fault(kind, object_id=0, xy=None, size=None, value=0.0, yaw=0.0, box=False):
    """An inject_fault request; `size` (semi-axes) makes an upright cylinder,
    or a box with `box`."""
    import math

    from retrieval_msgs.srv import InjectFault

    req = InjectFault.Request(kind=getattr(InjectFault.Request, kind), object_id=object_id, value=value)
    req.pose.orientation.z, req.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    if xy is not None:
        req.pose.position.x, req.pose.position.y = xy
    if size is not None:
        (req.a1, req.a2, req.a3), req.e1, req.e2 = size, 0.1, 0.1 if box else 1.0
    return req


def phase(name):
    """When the retrieval's feedback says the motion is in phase `name`."""
    return lambda fb: fb.stage == "executing" and fb.message.endswith(f": {name}")


def cleared(ros, logs, r, removed):
    assert r.success, r.message
    assert ros.spin_until(lambda: logs and len(logs[-1]["removed"]) == removed, 10), logs[-1:]
    assert logs[-1]["objects"] == [], logs[-1]


def test_an_unexpected_contact_is_felt_backed_off_from_and_the_target_taken_after_a_rescan(procs, ros):
    start_all(procs, "single")
    logs = truth_log(ros)
    # While the hand preshapes above it, the box slides 3 cm diagonally:
    # a fingertip comes down on its top.
    inject = Injector(ros, phase("preshape"), fault("MOVE_OBJECT", 1, xy=(0.03, 0.03)))
    r = retrieve(ros, feedback=inject)
    inject.check()
    why = inject.recovering()
    assert any("stopped by an outer contact" in m for m in why), inject.feedback
    assert r.anomalies >= 1 and r.rescans >= 1 and r.objects_removed == 1, r
    cleared(ros, logs, r, 1)
    log = procs.log("motion_coordinator")
    assert "unexpected contact during" in log and "backing off" in log, log[-3000:]


@pytest.mark.parametrize("during", ["lift", "transport"])
def test_a_target_lost_from_the_hand_is_noticed_and_taken_again(procs, ros, during):
    start_all(procs, "single")
    logs = truth_log(ros)
    # The held box leaves the hand (taken out and put back on the table).
    inject = Injector(ros, phase(during), fault("MOVE_OBJECT", 1, xy=(0.08, -0.06)))
    r = retrieve(ros, feedback=inject)
    inject.check()
    why = inject.recovering()
    assert any(m.startswith(f"{during}: the inner sensors lost the target") for m in why), inject.feedback
    assert r.anomalies >= 1 and r.rescans >= 1 and r.objects_removed == 1, r
    cleared(ros, logs, r, 1)
    assert f"lost contact with the target during {during}; backing off" in procs.log("motion_coordinator")


def test_closing_at_the_wrong_width_is_not_taken_for_the_planned_object(procs, ros):
    start_all(procs, "single")
    logs = truth_log(ros)
    # After the scan, the 50 x 70 mm box becomes an 18 x 70 mm slab where
    # it stood (single.yaml: the box at yaw 0.35).
    inject = Injector(ros, phase("preshape"), fault("REMOVE_OBJECT", 1),
                      fault("ADD_OBJECT", xy=(0.0, 0.0), size=(0.009, 0.035, 0.03), yaw=0.35, box=True))
    r = retrieve(ros, feedback=inject)
    inject.check()
    why = inject.recovering()
    assert any("enclose: closed at" in m and "the plan expected" in m for m in why), inject.feedback
    assert r.anomalies >= 1 and r.rescans >= 1, r
    # The cylinder is taken after the rescan: the truth counts it (id 2), not the box.
    cleared(ros, logs, r, 1)
    assert logs[-1]["removed"] == [2], logs[-1]


def test_an_object_added_mid_task_is_seen_by_the_next_scan_and_retrieved(procs, ros):
    start_all(procs, "single")
    logs = truth_log(ros)
    inject = Injector(ros, phase("lift"), fault("ADD_OBJECT", xy=(-0.08, -0.07), size=(0.02, 0.02, 0.03)))
    r = retrieve(ros, feedback=inject)
    inject.check()
    assert r.objects_removed == 2 and r.rescans >= 1, r
    cleared(ros, logs, r, 2)
    assert sorted(logs[-1]["removed"]) == [1, 2], logs[-1]


def test_tactile_noise_below_the_threshold_changes_nothing(procs, ros):
    start_all(procs, "single")
    logs = truth_log(ros)
    inject = Injector(ros, lambda fb: fb.stage == "scanning", fault("TACTILE_NOISE", value=0.03))
    r = retrieve(ros, feedback=inject)
    inject.check()
    # 0.03 N of noise against the 0.3 N contact threshold: no false contact.
    assert r.anomalies == 0 and r.attempts == 1 and r.objects_removed == 1, r
    cleared(ros, logs, r, 1)


def test_a_false_contact_from_tactile_noise_is_backed_off_from_and_the_retry_succeeds(procs, ros):
    start_all(procs, "single")
    logs = truth_log(ros)
    # 1 N of noise during the guarded approach: readings above the
    # threshold that no object makes. Quiet again once the coordinator
    # has backed off.
    inject = Injector(ros, phase("approach"), fault("TACTILE_NOISE", value=1.0))
    quiet = []

    def feedback(f):
        inject(f)
        if f.feedback.stage == "recovering" and not quiet:
            quiet.append(inject.client.call_async(fault("TACTILE_NOISE", value=0.0)))

    r = retrieve(ros, feedback=feedback)
    inject.check()
    assert quiet and quiet[0].done() and quiet[0].result().success
    assert any("stopped by an outer contact" in m for m in inject.recovering()), inject.feedback
    assert r.anomalies >= 1 and r.objects_removed == 1, r
    cleared(ros, logs, r, 1)
    # Nothing was touched: the contacts were noise.
    assert logs[-1]["collisions"] == [], logs[-1]


def test_a_driver_that_goes_silent_mid_grasp_is_noticed_its_motion_cancelled_and_the_task_completes(procs, ros):
    """The link to the hand arm's driver lost during the approach: the
    simulator (the driver) frozen for 4 s (SIGSTOP), as a network cut or a
    hung driver looks to the coordinator. Its joint states go silent, the
    motion in flight is cancelled, the hand backs off once the link is back,
    and the loop scans again and clears the table."""
    import os
    import signal
    import threading

    from sensor_msgs.msg import JointState

    start_all(procs, "single")
    logs = truth_log(ros)
    sim = procs.procs["scene_sim"][0]
    frozen, armed, last = [], [], []

    def arm(f):
        if phase("approach")(f.feedback):
            armed.append(True)

    def moving(m):
        # Frozen while the hand arm moves in the approach: a trajectory is in
        # flight, the motion the coordinator must cancel.
        q = list(m.position)
        if armed and not frozen and last and max(abs(a - b) for a, b in zip(q, last[-1])) > 1e-4:
            os.kill(sim.pid, signal.SIGSTOP)
            frozen.append(threading.Timer(4.0, os.kill, (sim.pid, signal.SIGCONT)))
            frozen[0].start()
        last.append(q)

    ros.node.create_subscription(JointState, "/hand_arm/joint_states", moving, reliable(10))
    try:
        r = retrieve(ros, feedback=arm)
    finally:
        if frozen:
            frozen[0].join()
        os.kill(sim.pid, signal.SIGCONT)
    assert frozen, "never frozen"
    cleared(ros, logs, r, 1)
    assert logs[-1]["collisions"] == [], logs[-1]
    log = procs.log("motion_coordinator")
    assert "the link to its driver is lost" in log, log[-3000:]
    assert "the link to the hand arm's driver is back" in log, log[-3000:]
    assert "the line was cancelled" in log or "the move was cancelled" in log, log[-3000:]
    assert r.attempts >= 2 and r.rescans >= 1, r
