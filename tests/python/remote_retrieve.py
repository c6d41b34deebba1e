"""An rclpy client of its own (for a test host of hosts.py): sends one
RetrieveObjects goal to /retrieve_objects, follows its feedback and the
simulator's truth log, and prints one JSON line with what it saw: whether and
when the goal was accepted, the stages, the result, the last truth log.

    remote_retrieve.py [--timeout S] [--max-attempts N]

Exit code 0 when a result arrived, 1 otherwise (the JSON says where it stopped).
Each change of stage is printed as it comes ("stage N: executing"), so that a
test can act at a stage.
"""
import argparse
import json
import sys
import time

import rclpy
from rclpy.action import ActionClient
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from retrieval_msgs.action import RetrieveObjects


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--timeout", type=float, default=300.0)
    ap.add_argument("--max-attempts", type=int, default=8)
    args = ap.parse_args()
    rclpy.init()
    node = rclpy.create_node("remote_retrieve")
    out = {"server_seen_s": None, "accepted": None, "accepted_s": None, "stages": [], "result": None, "truth": None}
    t0 = time.monotonic()
    logs = []
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(String, "/scene_sim/truth_log", lambda m: logs.append(json.loads(m.data)), qos)
    client = ActionClient(node, RetrieveObjects, "/retrieve_objects")

    def spin_until(pred, timeout):
        end = time.monotonic() + timeout
        while not pred() and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        return pred()

    def finish(code):
        out["truth"] = logs[-1] if logs else None
        out["elapsed_s"] = round(time.monotonic() - t0, 2)
        print(json.dumps(out), flush=True)
        node.destroy_node()
        rclpy.shutdown()
        sys.exit(code)

    if not spin_until(client.server_is_ready, 90):
        finish(1)
    out["server_seen_s"] = round(time.monotonic() - t0, 2)
    def on_feedback(f):
        stage = f.feedback.stage
        if not out["stages"] or out["stages"][-1] != stage:
            # One line per stage change, for a test that acts at a stage.
            print(f"stage {len(out['stages'])}: {stage}", flush=True)
        out["stages"].append(stage)

    sent = client.send_goal_async(RetrieveObjects.Goal(max_attempts=args.max_attempts),
                                  feedback_callback=on_feedback)
    if not spin_until(sent.done, 60):
        finish(1)
    handle = sent.result()
    out["accepted"] = bool(handle.accepted)
    out["accepted_s"] = round(time.monotonic() - t0, 2)
    if not handle.accepted:
        finish(1)
    result = handle.get_result_async()
    if not spin_until(result.done, args.timeout):
        finish(1)
    r = result.result().result
    out["result"] = {
        "success": r.success,
        "message": r.message,
        "objects_removed": r.objects_removed,
        "attempts": r.attempts,
        "anomalies": r.anomalies,
        "rescans": r.rescans,
        "left_object_ids": list(r.left_object_ids),
    }
    # The truth log of the end (published after the last removal).
    spin_until(lambda: logs and len(logs[-1].get("removed", [])) >= r.objects_removed, 10)
    finish(0)


if __name__ == "__main__":
    main()
