"""Records topics of a running graph to a rosbag2 recording in MCAP format
(zstd-compressed chunks), with each type's ROS 2 message definition and
RIHS01 hash embedded, so ``ros2 bag info/play``, Foxglove and the Python
readers (rosbags, mcap-ros2-support) open it.

    retrieval-record -o OUT_DIR [--topics T ...] [--exclude REGEX]
                     [--duration S] [--domain N]
                     [--settle REF:OUT[,OUT...] ...] [--settle-timeout S]

Topics are discovered while recording (every half second), so nodes may
start later; each is subscribed with the QoS its publishers offer (a
transient-local topic's latched message is recorded too). The messages are
stored as they arrived on the wire (serialized CDR, never decoded). Stops on
Ctrl-C / SIGTERM / --duration, closing the recording cleanly.

``--settle REF:OUT,...`` makes a stop wait for data still on its way: the
recorder goes on until every OUT topic holds a message stamped (its
``header.stamp``) at or after the newest one on REF, at most
``--settle-timeout`` seconds, and says which topic it gave up on. The demo
uses it so the recording ends with the outputs of the last subscan set,
whose messages carry that set's stamp.
"""
from __future__ import annotations

import argparse
import re
import signal
import struct
import sys
import time
from pathlib import Path

from .qos import subscription_qos, to_bag
from .types import UnknownType, definition, python_class, typestore

DEFAULT_EXCLUDE = r"^/parameter_events$"


class Recorder:
    def __init__(self, node, out: Path, topics, exclude, log=print):
        from rosbags.rosbag2 import StoragePlugin, Writer

        self.node = node
        self.topics = set(topics or [])
        self.exclude = re.compile(exclude) if exclude else None
        self.log = log
        self.store = typestore()
        self.writer = Writer(out, version=8, storage_plugin=StoragePlugin.MCAP)
        from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

        self.writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self.writer.open()
        self.connections = {}
        self.subs = []
        self.skipped = set()
        self.counts = {}
        # Newest header stamp (sec, nanosec) per topic whose type starts with a Header.
        self.stamps = {}

    def wanted(self, topic: str) -> bool:
        if self.topics:
            return topic in self.topics
        return not (self.exclude and self.exclude.search(topic))

    def discover(self):
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self.connections or topic in self.skipped or not self.wanted(topic):
                continue
            infos = self.node.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            type_name = types[0]
            try:
                cls = python_class(type_name)
                msgdef, rihs = definition(self.store, type_name)
            except (UnknownType, KeyError, AssertionError) as e:
                self.log(f"not recording {topic}: {e}")
                self.skipped.add(topic)
                continue
            hashes = {str(getattr(i, "topic_type_hash", "")) for i in infos}
            qos = subscription_qos(infos)
            conn = self.writer.add_connection(
                topic,
                type_name,
                msgdef=msgdef,
                rihs01=rihs,
                offered_qos_profiles=[to_bag(i.qos_profile) for i in infos],
            )
            self.connections[topic] = conn
            self.counts[topic] = 0

            stamped = next(iter(cls.get_fields_and_field_types().values()), None) == "std_msgs/Header"

            def on_msg(data, conn=conn, topic=topic, stamped=stamped):
                raw = bytes(data)
                self.writer.write(conn, time.time_ns(), raw)
                self.counts[topic] += 1
                if stamped:
                    stamp = header_stamp(raw)
                    if stamp is not None and stamp > self.stamps.get(topic, (-1, 0)):
                        self.stamps[topic] = stamp

            self.subs.append(self.node.create_subscription(cls, topic, on_msg, qos, raw=True))
            self.log(f"recording {topic} [{type_name}]" + (f" ({len(hashes)} type hashes seen)" if len(hashes) > 1 else ""))

    def unsettled(self, settle):
        """The OUT topics of ``settle`` ([(REF, [OUT, ...])]) with nothing
        stamped at or after their REF's newest message (REFs with no stamped
        message yet ask for nothing)."""
        behind = []
        for ref, outs in settle:
            want = self.stamps.get(ref)
            if want is not None:
                behind += [(t, ref) for t in outs if self.stamps.get(t, (-1, 0)) < want]
        return behind

    def close(self):
        self.writer.close()


def header_stamp(raw: bytes):
    """(sec, nanosec) of a serialized message that starts with a
    std_msgs/Header: the two 32-bit fields right after the 4-byte
    encapsulation header, in its byte order; None if too short."""
    if len(raw) < 12:
        return None
    order = "<" if raw[1] & 1 else ">"
    return struct.unpack(order + "iI", raw[4:12])


def settle_spec(text: str):
    """``REF:OUT,OUT`` as (REF, [OUT, ...])."""
    ref, sep, outs = text.partition(":")
    names = [t for t in outs.split(",") if t]
    if not sep or not ref.startswith("/") or not names or not all(t.startswith("/") for t in names):
        raise argparse.ArgumentTypeError(f"{text!r}: expected /REF:/OUT[,/OUT...]")
    return ref, names


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-o", "--output", required=True, type=Path, help="recording directory to create")
    ap.add_argument("--topics", nargs="*", default=None, help="only these topics (default: all)")
    ap.add_argument("--exclude", default=DEFAULT_EXCLUDE, help="regex of topics not to record")
    ap.add_argument("--duration", type=float, default=0.0, help="stop after this many seconds (0 = until Ctrl-C)")
    ap.add_argument("--domain", type=int, default=None, help="ROS domain (default: ROS_DOMAIN_ID)")
    ap.add_argument("--settle", type=settle_spec, action="append", default=[], metavar="/REF:/OUT[,/OUT...]",
                    help="on a stop, go on until each OUT topic has a message stamped at or after the newest on REF")
    ap.add_argument("--settle-timeout", type=float, default=20.0,
                    help="longest wait for --settle, seconds (default 20)")
    args = ap.parse_args(argv)
    if args.output.exists():
        print(f"retrieval-record: {args.output} exists already; not overwriting", file=sys.stderr)
        return 2
    from .session import Session

    ros = Session("retrieval_record", args.domain)
    rec = Recorder(ros.node, args.output, args.topics, args.exclude,
                   log=lambda m: print(f"retrieval-record: {m}", flush=True))
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    start = time.monotonic()
    next_discovery = 0.0

    def step():
        """Looks for new topics every half second; spins once."""
        nonlocal next_discovery
        if time.monotonic() >= next_discovery:
            rec.discover()
            next_discovery = time.monotonic() + 0.5
        ros.spin_once()

    try:
        while not stop and (args.duration <= 0 or time.monotonic() - start < args.duration):
            step()
        behind = rec.unsettled(args.settle)
        if behind:
            print("retrieval-record: stopping once " + ", ".join(sorted({t for t, _ in behind}))
                  + " catch up", flush=True)
        waited = time.monotonic()
        while behind and time.monotonic() < waited + args.settle_timeout:
            step()
            behind = rec.unsettled(args.settle)
        if behind:
            print("retrieval-record: gave up after {:.0f} s: ".format(args.settle_timeout)
                  + "; ".join(f"{t} has nothing stamped at or after the newest {ref}" for t, ref in behind), flush=True)
        elif args.settle:
            print(f"retrieval-record: settled in {time.monotonic() - waited:.1f} s", flush=True)
    finally:
        rec.close()
        total = sum(rec.counts.values())
        print(f"retrieval-record: {total} messages on {len(rec.counts)} topics written to {args.output}", flush=True)
        ros.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
