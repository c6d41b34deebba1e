"""An rclpy participant of its own (for a test host of hosts.py) that watches
the ROS graph: prints one JSON line with the seconds after which each expected
node appeared (null for one that never did within the timeout).

    graph_probe.py --expect gus [--expect segmentation ...] [--action /retrieve_objects] [--timeout S] [--hold S]

`--action NAME`: also wait until the RetrieveObjects action server NAME is
ready for a client (every one of its topics matched both ways); the JSON's
"action" is the seconds it took (null if never).

`--hold S`: after all appeared, keep watching S seconds more and report the
nodes that were lost again (a lease that ran out). Discovery follows rclpy's
own environment: ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE, ROS_STATIC_PEERS.
"""
import argparse
import json
import time

import rclpy


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--expect", action="append", default=[])
    ap.add_argument("--timeout", type=float, default=10.0)
    ap.add_argument("--hold", type=float, default=0.0)
    ap.add_argument("--action")
    args = ap.parse_args()
    rclpy.init()
    node = rclpy.create_node("graph_probe")
    t0 = time.monotonic()
    seen = {n: None for n in args.expect}
    lost = set()
    action, action_s = None, None
    if args.action:
        from rclpy.action import ActionClient
        from retrieval_msgs.action import RetrieveObjects
        action = ActionClient(node, RetrieveObjects, args.action)

    def waiting():
        return any(v is None for v in seen.values()) or (action is not None and action_s is None)

    def names():
        return {n for n, _ in node.get_node_names_and_namespaces()}

    while time.monotonic() - t0 < args.timeout and waiting():
        rclpy.spin_once(node, timeout_sec=0.05)
        now = names()
        for n in seen:
            if seen[n] is None and n in now:
                seen[n] = round(time.monotonic() - t0, 2)
        if action is not None and action_s is None and action.server_is_ready():
            action_s = round(time.monotonic() - t0, 2)
    if all(v is not None for v in seen.values()):
        end = time.monotonic() + args.hold
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.1)
            lost |= set(seen) - names()
    print(json.dumps({"seen": seen, "lost_later": sorted(lost), "action": action_s}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
