"""Replays a recording into a running graph with rclpy: every topic, or the
chosen ones, published from the recorded (serialized) messages with the QoS
they were recorded with, at the original timing, faster, or as fast as the
subscribers take them. The nodes cannot tell replayed data from live data.

    retrieval-replay RECORDING [--topics T ...] [--type T] [--rate R]
                     [--remap FROM:=TO ...] [--wait-subscribers S] [--domain N]

Exit codes: 0 replayed; 2 the recording is bad (missing, truncated, corrupt,
of another message type than asked, or of a type this environment has no
Python class for), with the reason on stderr.
"""
from __future__ import annotations

import argparse
import sys
import time

from .bag import BadRecording, Recording
from .qos import from_bag
from .types import UnknownType, python_class


def plan(recording: Recording, topics, expect_type):
    """The topics to replay, with their classes; raises BadRecording."""
    recorded = {t.name: t for t in recording.topics()}
    chosen = topics or sorted(recorded)
    missing = [t for t in chosen if t not in recorded]
    if missing:
        raise BadRecording(f"{recording.path}: no topic {', '.join(missing)} (it has {', '.join(sorted(recorded)) or 'none'})")
    out = {}
    for name in chosen:
        t = recorded[name]
        if expect_type and t.type_name != expect_type:
            raise BadRecording(f"{recording.path}: {name} holds {t.type_name}, not {expect_type}")
        try:
            out[name] = (t, python_class(t.type_name))
        except UnknownType as e:
            if topics:
                raise BadRecording(f"{recording.path}: unknown schema on {name}: {e}") from None
            print(f"retrieval-replay: skipping {name}: {e}", file=sys.stderr)
    if not out:
        raise BadRecording(f"{recording.path}: nothing this environment can replay")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("recording")
    ap.add_argument("--topics", nargs="*", default=None, help="only these topics (default: all)")
    ap.add_argument("--type", dest="expect_type", default=None, help="refuse unless the topics hold this type")
    ap.add_argument("--rate", type=float, default=1.0, help="timing factor (2 = twice as fast; 0 = no waiting)")
    ap.add_argument("--remap", nargs="*", default=[], help="FROM:=TO topic renames")
    ap.add_argument("--wait-subscribers", type=float, default=10.0,
                    help="wait up to this many seconds for a subscriber on each topic first")
    ap.add_argument("--ack-timeout", type=float, default=15.0,
                    help="wait up to this many seconds for the subscribers to acknowledge the last messages")
    ap.add_argument("--domain", type=int, default=None, help="ROS domain (default: ROS_DOMAIN_ID)")
    args = ap.parse_args(argv)
    remap = {}
    for r in args.remap:
        if ":=" not in r:
            print(f"retrieval-replay: bad remap '{r}' (FROM:=TO)", file=sys.stderr)
            return 2
        a, b = r.split(":=", 1)
        remap[a] = b
    try:
        recording = Recording(args.recording)
    except BadRecording as e:
        print(f"retrieval-replay: {e}", file=sys.stderr)
        return 2
    from .session import Session

    ros = Session("retrieval_replay", args.domain)
    node = ros.node
    code = 0
    sent = 0
    try:
        chosen = plan(recording, args.topics, args.expect_type)
        pubs = {}
        for name, (t, cls) in chosen.items():
            target = remap.get(name, name)
            pubs[name] = node.create_publisher(cls, target, from_bag(t.qos))
        # Let discovery match the subscribers before the first message.
        end = time.monotonic() + args.wait_subscribers
        while time.monotonic() < end and any(p.get_subscription_count() == 0 for p in pubs.values()):
            ros.spin_once()
        for name, p in pubs.items():
            if p.get_subscription_count() == 0:
                print(f"retrieval-replay: no subscriber on {remap.get(name, name)}; publishing anyway", file=sys.stderr)
        first_stamp = None
        start = time.monotonic()
        for topic, _, stamp, data in recording.messages(list(chosen)):
            if first_stamp is None:
                first_stamp = stamp
            if args.rate > 0:
                due = start + (stamp - first_stamp) / 1e9 / args.rate
                while time.monotonic() < due:
                    ros.spin_once(min(0.05, max(0.0, due - time.monotonic())))
            pubs[topic].publish(data)
            sent += 1
            ros.spin_once(0)
        # Reliable writers deliver the last samples (a large one may need
        # repairs) before the process and its writers go away.
        from rclpy.duration import Duration

        for name, p in pubs.items():
            if p.get_subscription_count() > 0 and not p.wait_for_all_acked(Duration(seconds=args.ack_timeout)):
                print(f"retrieval-replay: not every subscriber of {remap.get(name, name)} acknowledged "
                      f"within {args.ack_timeout} s", file=sys.stderr)
        end = time.monotonic() + 0.2
        while time.monotonic() < end:
            ros.spin_once()
        print(f"retrieval-replay: {sent} messages on {len(chosen)} topics replayed", flush=True)
    except BadRecording as e:
        print(f"retrieval-replay: {e} (after {sent} messages)", file=sys.stderr)
        code = 2
    finally:
        recording.close()
        ros.close()
    return code


if __name__ == "__main__":
    sys.exit(main())
