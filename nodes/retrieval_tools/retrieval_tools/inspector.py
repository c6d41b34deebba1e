"""Inspects the graph from rclpy, whoever started the nodes (our launcher or
a user's ``ros2 launch``):

    retrieval-inspect nodes                      # ros2 node list
    retrieval-inspect topics                     # ros2 topic list -t
    retrieval-inspect echo TOPIC [--count N]     # ros2 topic echo TOPIC
    retrieval-inspect hz TOPIC [--window S]      # ros2 topic hz TOPIC
    retrieval-inspect bw TOPIC [--window S]      # ros2 topic bw TOPIC
    retrieval-inspect call SERVICE [YAML]        # ros2 service call SERVICE TYPE YAML
    retrieval-inspect send-goal ACTION [YAML]    # ros2 action send_goal ACTION TYPE YAML --feedback
    retrieval-inspect scene [TOPIC]              # the scene's objects as a table
    retrieval-inspect plan [TOPIC]               # the current grasp plan as a table

Types are looked up in the graph. ``--domain N`` picks the ROS domain
(default ROS_DOMAIN_ID); ``--timeout S`` bounds every wait. Exit code 2 when
what was asked for is not there (no such topic, no answer in time, bad YAML).
"""
from __future__ import annotations

import argparse
import math
import sys
import time

import yaml

from .qos import subscription_qos
from .session import Session
from .types import UnknownType, python_class


class Failure(Exception):
    """What was asked for cannot be done; the message says why."""


def to_plain(msg):
    """A generated message as plain Python data (dicts, lists, numbers)."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {f: to_plain(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
    if isinstance(msg, (bytes, bytearray)):
        return list(msg)
    if isinstance(msg, (list, tuple)):
        return [to_plain(v) for v in msg]
    if hasattr(msg, "tolist"):
        return msg.tolist()
    if isinstance(msg, float) and not math.isfinite(msg):
        return str(msg)
    return msg


def fill(msg, values, path="") -> None:
    """Sets the fields of ``msg`` from a dict (as parsed from YAML)."""
    if not isinstance(values, dict):
        raise Failure(f"{path or 'the request'} must be a mapping, got {values!r}")
    fields = msg.get_fields_and_field_types()
    for k, v in values.items():
        if k not in fields:
            raise Failure(f"no field '{path}{k}' (fields: {', '.join(fields)})")
        cur = getattr(msg, k)
        if hasattr(cur, "get_fields_and_field_types"):
            fill(cur, v, f"{path}{k}.")
        else:
            try:
                setattr(msg, k, v)
            except (TypeError, ValueError, AssertionError) as e:
                raise Failure(f"field '{path}{k}': {e}") from None


class Graph(Session):
    def __init__(self, domain=None, timeout=10.0):
        super().__init__("retrieval_inspect", domain, timeout)

    def settle(self, seconds=1.5):
        """Lets discovery fill the graph."""
        self.spin_until(lambda: False, seconds)

    def topic_type(self, topic):
        found = self.spin_until(lambda: dict(self.node.get_topic_names_and_types()).get(topic))
        if not found:
            raise Failure(f"no topic {topic} in the graph")
        return found[0]

    def subscribe(self, topic, callback, raw=False):
        type_name = self.topic_type(topic)
        try:
            cls = python_class(type_name)
        except UnknownType as e:
            raise Failure(str(e)) from None
        infos = self.node.get_publishers_info_by_topic(topic)
        return self.node.create_subscription(cls, topic, callback, subscription_qos(infos), raw=raw), type_name


def cmd_nodes(g, args):
    g.settle()
    for name, ns in sorted(g.node.get_node_names_and_namespaces()):
        if name != "retrieval_inspect":
            print((ns.rstrip("/") + "/" + name) if ns != "/" else "/" + name)


def cmd_topics(g, args):
    g.settle()
    for topic, types in sorted(g.node.get_topic_names_and_types()):
        print(f"{topic} [{', '.join(types)}]")


def cmd_echo(g, args):
    got = []
    g.subscribe(args.topic, got.append)
    while len(got) < args.count:
        if not g.spin_until(lambda: len(got) >= args.count):
            if not got:
                raise Failure(f"nothing on {args.topic} within {g.timeout} s")
            break
    for m in got[: args.count]:
        print(yaml.safe_dump(to_plain(m), sort_keys=False, width=120).rstrip())
        print("---")


def cmd_rate(g, args, bandwidth):
    stamps, sizes = [], []

    def on(data):
        stamps.append(time.monotonic())
        sizes.append(len(data))

    g.subscribe(args.topic, on, raw=True)
    if not g.spin_until(lambda: stamps):
        raise Failure(f"nothing on {args.topic} within {g.timeout} s")
    g.spin_until(lambda: False, args.window)
    n = len(stamps)
    span = stamps[-1] - stamps[0] if n > 1 else 0.0
    if bandwidth:
        total = sum(sizes)
        rate = total / span if span > 0 else float("nan")
        print(f"{args.topic}: {total} bytes in {n} messages over {span:.2f} s: {rate / 1024:.1f} KiB/s, "
              f"mean {total / n:.0f} B, min {min(sizes)} B, max {max(sizes)} B")
    else:
        gaps = [b - a for a, b in zip(stamps, stamps[1:])]
        if not gaps:
            print(f"{args.topic}: 1 message in {args.window:.1f} s")
            return
        mean = sum(gaps) / len(gaps)
        sd = math.sqrt(sum((x - mean) ** 2 for x in gaps) / len(gaps))
        print(f"{args.topic}: average rate {1 / mean:.3f} Hz over {n} messages; "
              f"min {min(gaps):.4f} s max {max(gaps):.4f} s std dev {sd:.4f} s")


def _interface(g, names, key, what, suffix=""):
    """The Python class of the interface registered under ``key`` in the
    graph listing ``names()`` (minus ``suffix`` in its type name)."""
    found = g.spin_until(lambda: dict(names()).get(key))
    if not found:
        raise Failure(f"no {what} in the graph")
    try:
        return python_class(found[0].removesuffix(suffix))
    except UnknownType as e:
        raise Failure(str(e)) from None


def cmd_call(g, args):
    srv = _interface(g, g.node.get_service_names_and_types, args.service, f"service {args.service}")
    req = srv.Request()
    fill(req, yaml.safe_load(args.values) or {})
    client = g.node.create_client(srv, args.service)
    if not client.wait_for_service(timeout_sec=g.timeout):
        raise Failure(f"service {args.service} not available")
    fut = client.call_async(req)
    if not g.spin_until(fut.done):
        raise Failure(f"no answer from {args.service} within {g.timeout} s")
    print(yaml.safe_dump(to_plain(fut.result()), sort_keys=False, width=120).rstrip())


def cmd_send_goal(g, args):
    from rclpy.action import ActionClient

    # An action is known by its hidden feedback topic's type.
    action = _interface(g, g.node.get_topic_names_and_types, f"{args.action}/_action/feedback",
                        f"action {args.action}", suffix="_FeedbackMessage")
    goal = action.Goal()
    fill(goal, yaml.safe_load(args.values) or {})
    client = ActionClient(g.node, action, args.action)
    if not g.spin_until(client.server_is_ready):
        raise Failure(f"action server {args.action} not ready")
    fut = client.send_goal_async(goal, feedback_callback=lambda f: print(
        "feedback: " + yaml.safe_dump(to_plain(f.feedback), default_flow_style=True, width=200).strip(), flush=True))
    if not g.spin_until(fut.done):
        raise Failure("the goal was not answered")
    handle = fut.result()
    if not handle.accepted:
        raise Failure("goal rejected")
    print("goal accepted", flush=True)
    res = handle.get_result_async()
    if not g.spin_until(res.done, args.result_timeout):
        raise Failure(f"no result within {args.result_timeout} s")
    print(yaml.safe_dump(to_plain(res.result().result), sort_keys=False, width=120).rstrip())


def _latest(g, topic):
    got = []
    g.subscribe(topic, got.append)
    if not g.spin_until(lambda: got):
        raise Failure(f"nothing on {topic} within {g.timeout} s")
    g.spin_until(lambda: False, 0.3)
    return got[-1]


def table(rows, header):
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    lines = ["  ".join(str(h).ljust(w) for h, w in zip(header, widths))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(str(c).ljust(w) for c, w in zip(r, widths)) for r in rows]
    return "\n".join(lines)


def cmd_scene(g, args):
    msg = _latest(g, args.topic)
    rows = []
    for o in msg.objects:
        kind = "fitted" if o.status == 0 else "obstacle"
        rows.append([o.id, kind, f"{o.x:+.4f}", f"{o.y:+.4f}", f"{o.z:+.4f}",
                     f"{math.degrees(o.phi):+.1f} {math.degrees(o.theta):+.1f} {math.degrees(o.psi):+.1f}",
                     f"{o.a1:.4f} {o.a2:.4f} {o.a3:.4f}", f"{o.e1:.2f} {o.e2:.2f}", f"{o.fit_quality:.2f}",
                     o.split_from or ""])
    print(f"{len(rows)} objects on {args.topic}")
    print(table(rows, ["id", "kind", "x", "y", "z", "phi theta psi (deg)", "a1 a2 a3 (m)", "e1 e2", "quality", "split from"]))


def cmd_plan(g, args):
    msg = _latest(g, args.topic)
    d = to_plain(msg)
    flat = []

    def walk(prefix, v):
        if isinstance(v, dict):
            for k, x in v.items():
                walk(f"{prefix}{k}.", x)
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            flat.append([prefix.rstrip("."), f"{len(v)} entries"])
            for i, x in enumerate(v):
                walk(f"{prefix}{i}.", x)
        else:
            if isinstance(v, float):
                v = f"{v:.4f}"
            flat.append([prefix.rstrip("."), v])

    walk("", {k: v for k, v in d.items() if k != "header"})
    print(f"grasp plan on {args.topic}")
    print(table(flat, ["field", "value"]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Inspect the object-retrieval graph from rclpy.")
    ap.add_argument("--domain", type=int, default=None)
    ap.add_argument("--timeout", type=float, default=10.0)
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("nodes")
    sub.add_parser("topics")
    e = sub.add_parser("echo")
    e.add_argument("topic")
    e.add_argument("--count", type=int, default=1)
    for name in ("hz", "bw"):
        r = sub.add_parser(name)
        r.add_argument("topic")
        r.add_argument("--window", type=float, default=5.0)
    c = sub.add_parser("call")
    c.add_argument("service")
    c.add_argument("values", nargs="?", default="{}")
    s = sub.add_parser("send-goal")
    s.add_argument("action")
    s.add_argument("values", nargs="?", default="{}")
    s.add_argument("--result-timeout", type=float, default=600.0)
    sc = sub.add_parser("scene")
    sc.add_argument("topic", nargs="?", default="/scene_objects")
    pl = sub.add_parser("plan")
    pl.add_argument("topic", nargs="?", default="/grasp_plan")
    args = ap.parse_args(argv)
    g = Graph(args.domain, args.timeout)
    try:
        {
            "nodes": cmd_nodes,
            "topics": cmd_topics,
            "echo": cmd_echo,
            "hz": lambda g, a: cmd_rate(g, a, False),
            "bw": lambda g, a: cmd_rate(g, a, True),
            "call": cmd_call,
            "send-goal": cmd_send_goal,
            "scene": cmd_scene,
            "plan": cmd_plan,
        }[args.cmd](g, args)
    except Failure as e:
        print(f"retrieval-inspect: {e}", file=sys.stderr)
        return 2
    except yaml.YAMLError as e:
        print(f"retrieval-inspect: bad YAML: {e}", file=sys.stderr)
        return 2
    finally:
        g.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
