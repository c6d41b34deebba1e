"""Every node killed (SIGKILL) in the middle of a retrieval, while objects are
left, and started again by the launcher (`--respawn`, like `ros2 launch`'s
respawn): the retrieval goes on from a rescan and removes the objects left
after the restart; the simulator's truth shows each object removed once, none
lost; no other node crashes.

The simulator, the cell's world, is killed three times over: after the
first object is gone (the hand on its way back), while the hand holds an
object it is carrying, and in the middle of the first scan. Started again, it resumes the
world it kept in its `world_file` (as a restarted driver finds the real cell
as it was): removed objects stay removed, the held object stays in the hand."""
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


@pytest.mark.parametrize("victim,moment", [
    ("gus", "one removed"), ("image_coordinator", "one removed"), ("segmentation", "one removed"),
    ("retrieval_planner", "one removed"), ("motion_coordinator", "one removed"),
    ("scene_sim", "one removed"), ("scene_sim", "holding"), ("scene_sim", "scanning")])
def test_a_node_killed_mid_retrieval_is_started_again_and_the_retrieval_goes_on(domain_id, ros, tmp_path, victim,
                                                                                moment):
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    logs, hand = [], []
    ros.node.create_subscription(String, "/scene_sim/truth_log", lambda m: logs.append(json.loads(m.data)),
                                 reliable(1, transient=True))
    ros.node.create_subscription(JointState, "/hand_arm/joint_states", lambda m: hand.append(list(m.position)),
                                 reliable(10))

    scanner = []
    ros.node.create_subscription(JointState, "/scanner_arm/joint_states",
                                 lambda m: scanner.append(list(m.position)), reliable(10))

    def away(states):
        # The arms start at their safe positions: away is away from the first state.
        return len(states) > 1 and max(abs(a - b) for a, b in zip(states[-1], states[0])) > 0.01

    def hand_away():
        return away(hand)

    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    out = tmp_path / "run"
    launcher = subprocess.Popen([str(BIN_DIR / "retrieval_launch"), "--config-dir", str(REPO / "config"),
                                 "--retrieve", "--scene", SCENE, "--time-scale", "8", "--out", str(out),
                                 "--respawn", "--respawn-delay", "1"],
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    killed = None
    try:
        if moment == "scanning":
            # The first scan runs (every object left; it takes about 15 s).
            assert ros.spin_until(lambda: logs and away(scanner), 240), logs[-1:] or "no truth log"
            ros.spin_for(3)
            assert not logs[-1]["removed"], logs[-1]
        elif moment == "holding":
            # The hand carries an object (lifted, on its way to the drop-off).
            assert ros.spin_until(lambda: logs and logs[-1]["held"] is not None and hand_away(), 240), \
                logs[-1:] or "no truth log"
        else:
            # Work left: the first object is gone, two are on the table.
            assert ros.spin_until(lambda: logs and len(logs[-1]["removed"]) == 1, 240), \
                logs[-1:] or "no truth log"
        at_kill = logs[-1]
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
    if victim == "scene_sim":
        # It resumed the world it left, holding what it held.
        held = at_kill["held"]
        resumed = f"{len(at_kill['removed'])} removed" + (f", the hand holding object {held}" if held else "")
        assert "resumed the world of" in log and resumed in log, log[-3000:]
        # Nothing fell when it resumed (a held object slipping would).
        assert not [f for f in truth["fell_off"] + truth["dropped"] if f["during"] == "resuming"], truth
