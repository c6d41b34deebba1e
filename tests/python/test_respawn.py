"""Every node but the simulator killed (SIGKILL) in the middle of a retrieval,
while objects are left, and started again by the launcher (`--respawn`, like
`ros2 launch`'s respawn): the retrieval goes on from a rescan and removes the
objects left after the restart; the simulator's truth shows each object
removed once, none lost; no other node crashes.

The simulator is not in the list: it is the world, and a restarted simulator
loads its scene afresh (the removed objects come back), so "nothing lost or
duplicated" cannot hold for it (README, known limitations)."""
import json
import os
import signal
import subprocess
import time

import pytest

from conftest import BIN_DIR, REPO, reliable

pytestmark = pytest.mark.timeout(420)

SCENE, COUNT = "three_separated", 3


def children_of(pid):
    """{name: pid} of the processes `pid` started."""
    out = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                name = os.path.basename(f.read().split(b"\0")[0].decode())
        except OSError:
            continue
        if int(fields[1]) == pid:
            out[name] = int(entry)
    return out


@pytest.mark.parametrize("victim", ["gus", "image_coordinator", "segmentation", "retrieval_planner",
                                    "motion_coordinator"])
def test_a_node_killed_mid_retrieval_is_started_again_and_the_retrieval_goes_on(domain_id, ros, tmp_path, victim):
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    logs, hand = [], []
    ros.node.create_subscription(String, "/scene_sim/truth_log", lambda m: logs.append(json.loads(m.data)),
                                 reliable(1, transient=True))
    ros.node.create_subscription(JointState, "/hand_arm/joint_states", lambda m: hand.append(list(m.position)),
                                 reliable(10))

    def hand_away():
        # The arm starts at its safe position: away is away from the first state.
        return len(hand) > 1 and max(abs(a - b) for a, b in zip(hand[-1], hand[0])) > 0.01

    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    out = tmp_path / "run"
    launcher = subprocess.Popen([str(BIN_DIR / "retrieval_launch"), "--config-dir", str(REPO / "config"),
                                 "--retrieve", "--scene", SCENE, "--time-scale", "8", "--out", str(out),
                                 "--respawn", "--respawn-delay", "1"],
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    killed = None
    try:
        # Work left: the first object is gone, two are on the table.
        assert ros.spin_until(lambda: logs and len(logs[-1]["removed"]) == 1, 240), logs[-1:] or "no truth log"
        if victim == "motion_coordinator":
            # Killed with the hand away from its safe position (at the
            # drop-off or on its way back): the new coordinator must bring
            # it back before the scanner may move (the interlock).
            assert hand_away(), hand[-1:]
        before = children_of(launcher.pid)
        assert victim in before, before
        killed = before[victim]
        os.kill(killed, signal.SIGKILL)
        stdout, stderr = launcher.communicate(timeout=300)
    finally:
        if launcher.poll() is None:
            launcher.send_signal(signal.SIGINT)
            try:
                launcher.communicate(timeout=30)
            except subprocess.TimeoutExpired:
                launcher.kill()
                launcher.communicate()
    console = stdout + stderr
    assert launcher.returncode == 0, console[-4000:]
    assert f"[retrieval_launch] {victim} ended (signal: 9" in stderr, stderr[-3000:]
    assert f"[retrieval_launch] {victim} started again" in stderr, stderr[-3000:]
    # No other node ended before the stop, and every one stopped cleanly.
    assert stderr.count("ended (") == 1, stderr[-3000:]
    assert "killed" not in stderr.replace("(signal: 9", ""), stderr[-3000:]
    # The truth: every object removed, each once, none left.
    ros.spin_until(lambda: logs and len(logs[-1]["removed"]) == COUNT, 10)
    truth = logs[-1]
    assert sorted(truth["removed"]) == list(range(1, COUNT + 1)), truth
    assert truth["objects"] == [], truth
    if victim == "motion_coordinator":
        # The goal died with it; the launcher sent it again to the new one.
        assert "sending the goal again" in stderr, stderr[-3000:]
        assert f"done: {COUNT - 1} object(s) removed" in stdout, stdout[-2000:]
    else:
        assert f"done: {COUNT} object(s) removed" in stdout, stdout[-2000:]
    # The new process served: its log goes on after the kill.
    log = (out / "logs" / f"{victim}.log").read_text()
    assert log.count("started on ROS domain") == 2, log[-2000:]
