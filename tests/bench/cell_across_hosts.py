"""The demo retrieval with the nodes on one host and split over three hosts
(network namespaces, tests/python/hosts.py; the rclpy client on a fourth) at
several packet-loss shares, several runs each, alternating; prints the
reliability table of the README.

    sudo .venv-ros/bin/python tests/bench/cell_across_hosts.py [--runs 3] [--loss 0,0.02,0.05] [--domain 180] [--logs DIR]

Needs root, `ip`, `nft`, the release build (cargo build --workspace --release)
and the ROS venv (tests/python/setup_ros_env.sh).
"""
import argparse
import json
import os
import statistics
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "python"))
os.environ.setdefault("RETRIEVAL_BIN_DIR", str(REPO / "target" / "release"))

import conftest  # noqa: E402
import hosts as hosts_mod  # noqa: E402
from test_hosts import DEMO_OBJECTS, HOSTS, collisions, run_cell  # noqa: E402


def one_run(domain, loss, tmp):
    procs = conftest.Processes(domain, tmp)
    try:
        if loss is None:
            out = run_cell(procs, None)
            dropped = 0
        else:
            with hosts_mod.Hosts(HOSTS, tag=f"rb{domain}") as h:
                for name in h.names:
                    h.set_loss(name, loss)
                out = run_cell(procs, h)
                dropped = sum(h.dropped(name) for name in h.names)
    finally:
        procs.stop_all()
    return out, dropped


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--loss", default="0,0.02,0.05", help="shares of UDP packets each host loses")
    ap.add_argument("--domain", type=int, default=180)
    ap.add_argument("--logs", help="keep every run's node and client logs in this folder")
    args = ap.parse_args()
    ok, why = hosts_mod.available()
    if not ok:
        sys.exit(f"network namespaces: {why}")
    configs = [None] + [float(x) for x in args.loss.split(",")]
    rows = {c: [] for c in configs}
    domain = args.domain
    with tempfile.TemporaryDirectory() as scratch:
        tmp = args.logs or scratch
        for run in range(args.runs):
            for c in configs:
                d = Path(tmp) / f"{'one-host' if c is None else f'loss-{c}'}-run{run + 1}"
                d.mkdir(parents=True, exist_ok=True)
                out, dropped = one_run(domain, c, d)
                domain += 1
                rows[c].append((out, dropped))
                r = out.get("result") or {}
                stop = ("" if r else " (no action server seen)" if out.get("server_seen_s") is None
                        else " (goal acceptance never arrived)" if out.get("accepted") is None else " (no result)")
                print(f"run {run + 1}, {'one host' if c is None else f'{c:.0%} loss'}: "
                      f"{r.get('objects_removed')} removed{stop}, {out.get('elapsed_s')} s, {dropped} packets dropped",
                      file=sys.stderr, flush=True)
    reference = [collisions(o) for o, _ in rows[None] if o.get("truth")]
    print(f"The demo ({DEMO_OBJECTS} objects, time scale 8, physical world), {args.runs} runs each, alternating:\n")
    print("| placement | loss per host | runs | cleared | objects lost or doubled | true collisions as on one host | client saw accept and result | packets dropped (median) | time (median) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for c in configs:
        outs = rows[c]
        cleared = sum(1 for o, _ in outs if (o.get("result") or {}).get("success")
                      and (o.get("result") or {}).get("objects_removed") == DEMO_OBJECTS)
        # From the simulator's truth (unknown when the client saw no end).
        known = [o["truth"]["removed"] for o, _ in outs if o.get("truth") and o.get("result")]
        lost = sum(abs(DEMO_OBJECTS - len(set(r))) + len(r) - len(set(r)) for r in known)
        lost = f"{lost}" + ("" if len(known) == len(outs) else f" ({len(outs) - len(known)} runs unknown)")
        same = sum(1 for o, _ in outs if o.get("truth") and reference and collisions(o) == reference[0])
        told = sum(1 for o, _ in outs if o.get("accepted") and o.get("result") is not None)
        times = [o["elapsed_s"] for o, _ in outs if o.get("elapsed_s") is not None]
        drops = statistics.median([d for _, d in outs])
        place = "one host" if c is None else "3 hosts + client"
        loss = "-" if c is None else f"{c:.0%}"
        print(f"| {place} | {loss} | {len(outs)} | {cleared} | {lost} | {same} | {told} | {drops:.0f} | {statistics.median(times):.1f} s |")
    print(f"\n(the one-host runs' true collisions: {json.dumps(reference[0] if reference else None)})")


if __name__ == "__main__":
    main()
