"""Starts of the cell over a lossy network, each seen from rclpy: the six
nodes on their hosts (as in tests/python/test_hosts.py) and an rclpy graph
probe on the client's host, started at once, every host losing a share of
the UDP packets it sends. Counts the starts in which rclpy did not see
every node and the motion coordinator's action server ready within the
timeout (these misses were for good before rustdds 18).

    sudo .venv-ros/bin/python tests/bench/discovery_under_loss.py [--starts 20] [--loss 0.05] [--timeout 30] [--domain 190]

Needs root, `ip`, `nft`, the release build and the ROS venv.
"""
import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "python"))
os.environ.setdefault("RETRIEVAL_BIN_DIR", str(REPO / "target" / "release"))

import conftest  # noqa: E402
import hosts as hosts_mod  # noqa: E402
from test_hosts import HOSTS, start_seen_from_rclpy  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=20)
    ap.add_argument("--loss", type=float, default=0.05)
    ap.add_argument("--timeout", type=float, default=30.0)
    ap.add_argument("--domain", type=int, default=190)
    args = ap.parse_args()
    ok, why = hosts_mod.available()
    if not ok:
        sys.exit(f"network namespaces: {why}")
    misses, slowest = 0, 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.starts):
            d = Path(tmp) / f"start{k}"
            d.mkdir()
            procs = conftest.Processes(args.domain + k, d)
            try:
                with hosts_mod.Hosts(HOSTS, tag=f"dl{args.domain + k}") as h:
                    for name in h.names:
                        h.set_loss(name, args.loss)
                    try:
                        out = start_seen_from_rclpy(procs, h, "", args.timeout)
                    except AssertionError:  # the probe printed nothing
                        out = None
            finally:
                procs.stop_all()
            seen = [] if out is None else [*out["seen"].values(), out["action"]]
            miss = out is None or any(t is None for t in seen)
            misses += miss
            if not miss:
                slowest = max(slowest, *seen)
            print(f"start {k + 1}: {'MISS ' if miss else ''}{json.dumps(out)}", file=sys.stderr, flush=True)
    print(f"{misses} of {args.starts} starts missed a node or the action for {args.timeout:.0f} s "
          f"at {args.loss:.0%} loss; the others saw everything within {slowest:.2f} s")


if __name__ == "__main__":
    main()
