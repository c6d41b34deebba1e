"""Resident memory of every node over repeated scans on one set of nodes.

Starts the six nodes (the simulator at time scale 10, the others on its
/clock), sends SCANS scan_region goals of 0.30 m x 0.30 m from rclpy and
prints each node's RSS (MiB) at the start and after every scan.

    cargo build --workspace --release
    .venv-ros/bin/python tests/bench/node_memory.py [SCANS] [--domain D]
"""
import argparse
import os
import subprocess
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("RETRIEVAL_BIN_DIR", REPO / "target" / "release"))
NODES = ["scene_sim", "gus", "image_coordinator", "segmentation", "retrieval_planner", "motion_coordinator"]


def rss_mib(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS"):
                return int(line.split()[1]) // 1024
    return -1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scans", nargs="?", type=int, default=5)
    ap.add_argument("--domain", type=int, default=131)
    args = ap.parse_args()
    import rclpy
    from rclpy.action import ActionClient
    from retrieval_msgs.action import ScanRegion

    env = dict(os.environ, ROS_DOMAIN_ID=str(args.domain), RETRIEVAL_CONFIG_DIR=str(REPO / "config"))
    procs = {}
    try:
        for n in NODES:
            extra = ["-p", "time_scale:=10.0"] if n == "scene_sim" else ["-p", "use_sim_time:=true"]
            procs[n] = subprocess.Popen([str(BIN / n), "--ros-args", *extra], env=env,
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            time.sleep(0.3)  # see README, known limitations
        rclpy.init(domain_id=args.domain)
        node = rclpy.create_node("node_memory")
        client = ActionClient(node, ScanRegion, "/scan_region")
        end = time.time() + 30
        while not client.server_is_ready() and time.time() < end:
            rclpy.spin_once(node, timeout_sec=0.1)
        print("start  ", {n: rss_mib(p.pid) for n, p in procs.items()}, flush=True)
        for k in range(args.scans):
            goal = ScanRegion.Goal(length_x=0.30, length_y=0.30)
            goal.world_from_region.orientation.w = 1.0
            sent = client.send_goal_async(goal)
            while not sent.done():
                rclpy.spin_once(node, timeout_sec=0.05)
            result = sent.result().get_result_async()
            while not result.done():
                rclpy.spin_once(node, timeout_sec=0.05)
            end = time.time() + 2
            while time.time() < end:
                rclpy.spin_once(node, timeout_sec=0.05)
            ok = result.result().result.success
            print(f"scan {k + 1}{'' if ok else ' (failed)'}", {n: rss_mib(p.pid) for n, p in procs.items()}, flush=True)
    finally:
        for p in procs.values():
            p.terminate()
        for p in procs.values():
            p.wait()


if __name__ == "__main__":
    main()
