"""A soak: ROUNDS retrievals back to back on one set of nodes.

Starts the six nodes once (the simulator at time scale 8 on the physical
world, the others on its /clock); each round puts the three objects of
`three_separated` back on the table through the simulator's
`~/inject_fault` (ADD_OBJECT, at their scene poses and sizes), sends one
`retrieve_objects` goal from rclpy and waits for its result. After every
round it reads each node's resident memory, open file descriptors and
threads from /proc. Prints one line per round and, at the end, the table of
the README: memory at round 5 and at the last round, the growth, descriptors
and threads at both, and the round times (median, slowest) with the check
of issue 14 (growth under 10 %, no descriptor or thread leak, no round
slower than twice the median). Exit code 0 when every check holds.

    cargo build --workspace --release
    .venv-ros/bin/python tests/bench/soak.py [ROUNDS] [--domain D] [--logs DIR]
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("RETRIEVAL_BIN_DIR", REPO / "target" / "release"))
NODES = ["scene_sim", "gus", "image_coordinator", "segmentation", "retrieval_planner", "motion_coordinator"]
SCENE = "three_separated"
# The scene's objects (config/scenes/three_separated.yaml): superquadric
# semi-axes and squareness, centre on the table (z = the third semi-axis).
OBJECTS = [
    # x, y, yaw, a1, a2, a3, e1, e2
    (-0.08, -0.07, 0.5, 0.02, 0.03, 0.025, 0.1, 0.1),   # box
    (0.07, -0.05, 0.0, 0.025, 0.025, 0.04, 0.1, 1.0),   # can (upright cylinder)
    (0.0, 0.08, -0.4, 0.02, 0.03, 0.02, 1.0, 1.0),      # egg (ellipsoid)
]


def proc_stats(pid):
    rss = -1
    threads = -1
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS"):
                rss = int(line.split()[1]) / 1024.0
            elif line.startswith("Threads"):
                threads = int(line.split()[1])
    fds = len(os.listdir(f"/proc/{pid}/fd"))
    return rss, fds, threads


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rounds", nargs="?", type=int, default=50)
    ap.add_argument("--domain", type=int, default=171)
    ap.add_argument("--logs", help="keep the nodes' logs in this folder")
    args = ap.parse_args()
    import rclpy
    from rclpy.action import ActionClient
    from retrieval_msgs.action import RetrieveObjects
    from retrieval_msgs.srv import InjectFault

    logs = Path(args.logs or tempfile.mkdtemp(prefix="soak-"))
    logs.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, ROS_DOMAIN_ID=str(args.domain), RETRIEVAL_CONFIG_DIR=str(REPO / "config"))
    procs = {}
    ok = True
    try:
        for n in NODES:
            extra = (["-p", f"scene_file:={SCENE}", "-p", "time_scale:=8.0"] if n == "scene_sim"
                     else ["-p", "use_sim_time:=true"])
            out = open(logs / f"{n}.log", "w")
            procs[n] = subprocess.Popen([str(BIN / n), "--ros-args", *extra], env=env, stdout=out,
                                        stderr=subprocess.STDOUT)
        rclpy.init(domain_id=args.domain)
        node = rclpy.create_node("soak")

        def spin_until(done, timeout):
            end = time.monotonic() + timeout
            while not done() and time.monotonic() < end:
                rclpy.spin_once(node, timeout_sec=0.05)
            return done()

        client = ActionClient(node, RetrieveObjects, "/retrieve_objects")
        fault = node.create_client(InjectFault, "/scene_sim/inject_fault")
        if not spin_until(lambda: client.server_is_ready() and fault.service_is_ready(), 60):
            sys.exit("the nodes did not come up")
        rows = []
        for k in range(1, args.rounds + 1):
            if k > 1:  # the first round has the scene's own objects
                for x, y, yaw, a1, a2, a3, e1, e2 in OBJECTS:
                    req = InjectFault.Request(kind=InjectFault.Request.ADD_OBJECT, a1=a1, a2=a2, a3=a3, e1=e1, e2=e2)
                    req.pose.position.x, req.pose.position.y, req.pose.position.z = x, y, a3
                    req.pose.orientation.z, req.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
                    f = fault.call_async(req)
                    if not spin_until(f.done, 30) or not f.result().success:
                        sys.exit(f"round {k}: adding an object failed: {f.result() if f.done() else 'no answer'}")
            t0 = time.monotonic()
            sent = client.send_goal_async(RetrieveObjects.Goal(max_attempts=8))
            if not spin_until(sent.done, 60) or not sent.result().accepted:
                sys.exit(f"round {k}: the goal was not accepted")
            res = sent.result().get_result_async()
            if not spin_until(res.done, 600):
                sys.exit(f"round {k}: no result within 600 s")
            r = res.result().result
            dt = time.monotonic() - t0
            stats = {n: proc_stats(p.pid) for n, p in procs.items()}
            rows.append((dt, r.objects_removed, r.success, stats))
            print(f"round {k}: {r.objects_removed} removed, {'ok' if r.success else 'FAILED: ' + r.message}, "
                  f"{dt:.1f} s, RSS MiB " + json.dumps({n: round(s[0], 1) for n, s in stats.items()}), flush=True)
            ok &= r.success and r.objects_removed == len(OBJECTS)
        # The report.
        base = rows[min(4, len(rows) - 1)][3]
        last = rows[-1][3]
        print(f"\n{len(rows)} rounds of {SCENE} (3 objects each) on one set of nodes:\n")
        print("| node | RSS round 5 (MiB) | RSS round %d (MiB) | growth | fds 5 → %d | threads 5 → %d |" % ((len(rows),) * 3))
        print("|---|---|---|---|---|---|")
        for n in NODES:
            (r5, f5, t5), (rl, fl, tl) = base[n], last[n]
            growth = (rl - r5) / r5
            ok &= growth < 0.10 and fl <= f5 and tl <= t5
            print(f"| {n} | {r5:.1f} | {rl:.1f} | {growth:+.1%} | {f5} → {fl} | {t5} → {tl} |")
        times = [r[0] for r in rows]
        med, worst = statistics.median(times), max(times)
        ok &= worst <= 2 * med
        cleared = sum(1 for r in rows if r[2] and r[1] == len(OBJECTS))
        print(f"\nrounds cleared: {cleared} of {len(rows)}; round time median {med:.1f} s, slowest {worst:.1f} s "
              f"({worst / med:.2f}x the median); checks (growth < 10 %, no fd or thread leak, slowest < 2x median): "
              f"{'all hold' if ok else 'NOT ALL HOLD'}")
        print(f"logs: {logs}")
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(2)
        for p in procs.values():
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
