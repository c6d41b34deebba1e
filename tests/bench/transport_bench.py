"""Transport benchmark: latency and throughput of large samples between the
Rust nodes' stack (ros2-client over RustDDS) and rclpy (Fast DDS), on one host,
all pairs in one run.

For each sample size (64 KiB, 1.6 MB, 6.4 MB) and each pair

    Rust -> Rust, Rust -> rclpy, rclpy -> rclpy over UDP (shared memory off),
    rclpy -> rclpy with shared memory (Fast DDS's default transports),

a publisher process sends sensor_msgs/Image samples stamped with their send
time to a subscriber process (reliable, volatile, keep last COUNT):
- latency: 30 samples 200 ms apart (6.4 MB: 300 ms), receive time - stamp;
- throughput: samples back to back, bytes received / (last receive - first send).
Repair: Rust -> Rust and rclpy -> rclpy (UDP) inside a network namespace of
their own where nftables drops 1 % of the datagrams on the way out (loopback),
so nearly every large sample loses fragments: its latency is the repair time.

Each configuration runs --runs times (default 3); the table gives medians over
the runs of each run's p50 and p99. rclpy processes use the shipped
config/fastdds_large_data.xml (4 MiB socket buffers), or its UDP-only half.

    cargo build --release -p transport_bench
    tests/python/setup_ros_env.sh
    sudo sysctl -w net.core.rmem_max=4194304
    .venv-ros/bin/python tests/bench/transport_bench.py [--runs 3] [--sizes 65536,1600000,6400000] [--no-repair]

Needs root for the repair rows (network namespace and nftables; apt-get install nftables).
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("RETRIEVAL_BIN_DIR", REPO / "target" / "release")) / "transport_bench"
PROFILE = REPO / "config" / "fastdds_large_data.xml"
NETNS = "retrieval-bench"


# ---- the rclpy ends -------------------------------------------------------

def qos(depth):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(1, depth),
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


def latched():
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def py_pub(size, count, period_ms):
    import rclpy
    from sensor_msgs.msg import Image
    from std_msgs.msg import String

    rclpy.init()
    node = rclpy.create_node("transport_bench_pub")
    pub = node.create_publisher(Image, "/bench/images", qos(count))
    ready = []
    node.create_subscription(String, "/bench/ready", ready.append, latched())
    end = time.monotonic() + 60
    while not ready and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    if not ready:
        sys.exit("no subscriber announced itself on /bench/ready within 60 s")
    t = time.monotonic() + 1.5
    while time.monotonic() < t:
        rclpy.spin_once(node, timeout_sec=0.05)
    data = bytes([0x5A]) * size
    first = None
    for k in range(count):
        msg = Image(height=1, width=size, encoding="8UC1", step=size)
        msg.data = data
        ns = time.time_ns()
        first = first or ns
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        msg.header.frame_id = str(k)
        pub.publish(msg)
        if period_ms:
            t = time.monotonic() + period_ms / 1000
            while time.monotonic() < t:
                rclpy.spin_once(node, timeout_sec=max(0.0, min(0.01, t - time.monotonic())))
    t = time.monotonic() + 5
    while time.monotonic() < t:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps({"first_send_ns": first}))


def py_sub(count, timeout):
    import rclpy
    from sensor_msgs.msg import Image
    from std_msgs.msg import String

    rclpy.init()
    node = rclpy.create_node("transport_bench_sub")
    lat, last = [], [0]

    def got(m):
        now = time.time_ns()
        last[0] = now
        lat.append(now - (m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec))

    node.create_subscription(Image, "/bench/images", got, qos(count))
    ready = node.create_publisher(String, "/bench/ready", latched())
    ready.publish(String(data="ready"))
    end = time.monotonic() + timeout
    while len(lat) < count and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps({"received": len(lat), "latency_ns": lat, "last_receive_ns": last[0]}))


# ---- the orchestrator -----------------------------------------------------

def fastdds_env(kind, tmp):
    env = dict(os.environ)
    env.pop("FASTDDS_BUILTIN_TRANSPORTS", None)
    if kind == "shm":
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(PROFILE)
    else:
        udp = Path(tmp) / "udp_only.xml"
        text = PROFILE.read_text().replace("        <transport_id>shm_default</transport_id>\n      </userTransports>", "      </userTransports>")
        udp.write_text(text)
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(udp)
    return env


def command(side, mode, args):
    if side == "rust":
        return [str(BIN), mode, *map(str, args)]
    return [sys.executable, __file__, f"py-{mode}", *map(str, args)]


def run_pair(pub_side, sub_side, size, count, period_ms, domain, fastdds, tmp, netns=False):
    env = fastdds_env(fastdds, tmp)
    env["ROS_DOMAIN_ID"] = str(domain)
    prefix = ["ip", "netns", "exec", NETNS] if netns else []
    timeout = 60 + count * (period_ms / 1000 + size / 2e6)
    sub = subprocess.Popen(prefix + command(sub_side, "sub", [count, timeout]), stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env, text=True)
    time.sleep(0.5)
    pub = subprocess.Popen(prefix + command(pub_side, "pub", [size, count, period_ms]), stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env, text=True)
    try:
        s_out, _ = sub.communicate(timeout=timeout + 30)
        p_out, _ = pub.communicate(timeout=90)
    except subprocess.TimeoutExpired:
        for p in (sub, pub):
            p.kill()
            p.wait()
        return None
    try:
        s = json.loads(s_out.strip().splitlines()[-1])
        p = json.loads(p_out.strip().splitlines()[-1])
    except (IndexError, json.JSONDecodeError):
        return None
    s["first_send_ns"] = p.get("first_send_ns")
    return s


def percentile(xs, q):
    xs = sorted(xs)
    if not xs:
        return float("nan")
    k = (len(xs) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(xs) - 1)
    return xs[lo] + (xs[hi] - xs[lo]) * (k - lo)


PAIRS = [
    ("Rust -> Rust", "rust", "rust", "udp"),
    ("Rust -> rclpy", "rust", "py", "udp"),
    ("rclpy -> rclpy, UDP", "py", "py", "udp"),
    ("rclpy -> rclpy, shared memory", "py", "py", "shm"),
]


def make_netns(loss_permille):
    subprocess.run(["ip", "netns", "del", NETNS], stderr=subprocess.DEVNULL)
    subprocess.run(["ip", "netns", "add", NETNS], check=True)
    ex = ["ip", "netns", "exec", NETNS]
    subprocess.run(ex + ["ip", "link", "set", "lo", "up"], check=True)
    subprocess.run(ex + ["ip", "link", "set", "lo", "multicast", "on"], check=True)
    subprocess.run(ex + ["ip", "route", "add", "224.0.0.0/4", "dev", "lo"], check=True)
    subprocess.run(ex + ["nft", "add", "table", "inet", "loss"], check=True)
    subprocess.run(ex + ["nft", "add", "chain", "inet", "loss", "out", "{ type filter hook output priority 0; }"], check=True)
    subprocess.run(ex + ["nft", "add", "rule", "inet", "loss", "out", "meta", "l4proto", "udp", "numgen", "random", "mod", "1000", "<", str(loss_permille), "drop"], check=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--sizes", default="65536,1600000,6400000")
    ap.add_argument("--no-repair", action="store_true")
    ap.add_argument("--domain-base", type=int, default=150)
    ap.add_argument("--json", help="write every run's numbers here")
    ap.add_argument("--only", help="run only the configurations whose name contains this")
    args = ap.parse_args()
    if not BIN.exists():
        sys.exit(f"{BIN} is not built: cargo build --release -p transport_bench")
    sizes = [int(s) for s in args.sizes.split(",")]
    domain = args.domain_base
    rows, raw = [], []
    tmp = tempfile.mkdtemp()
    configs = [(name, ps, ss, fd, False) for name, ps, ss, fd in PAIRS]
    repair = not args.no_repair and os.geteuid() == 0 and shutil.which("nft")
    if repair:
        configs += [("Rust -> Rust, 1 % loss", "rust", "rust", "udp", True), ("rclpy -> rclpy, UDP, 1 % loss", "py", "py", "udp", True)]
    elif not args.no_repair:
        print("repair rows skipped: they need root and nftables", file=sys.stderr)
    try:
        if repair:
            make_netns(10)
        if args.only:
            configs = [c for c in configs if args.only in c[0]]
        for size in sizes:
            lat_count, lat_period = (20, 300) if size > 4_000_000 else (30, 200)
            thr_count = max(10, min(200, int(64e6 // size)))
            for name, ps, ss, fd, netns in configs:
                p50s, p99s, thrs, lost = [], [], [], 0
                for _ in range(args.runs):
                    domain = args.domain_base + (domain - args.domain_base + 1) % 80
                    r = run_pair(ps, ss, size, lat_count, lat_period, domain, fd, tmp, netns)
                    if r and r["received"]:
                        ms = [x / 1e6 for x in r["latency_ns"]]
                        p50s.append(percentile(ms, 0.5))
                        p99s.append(percentile(ms, 0.99))
                        lost += lat_count - r["received"]
                    else:
                        lost += lat_count
                    raw.append({"config": name, "size": size, "kind": "latency", "result": r})
                    if netns:
                        continue
                    domain = args.domain_base + (domain - args.domain_base + 1) % 80
                    t = run_pair(ps, ss, size, thr_count, 0, domain, fd, tmp, netns)
                    if t and t["received"] and t["first_send_ns"]:
                        secs = (t["last_receive_ns"] - t["first_send_ns"]) / 1e9
                        thrs.append(t["received"] * size / secs / 1e6)
                    raw.append({"config": name, "size": size, "kind": "throughput", "result": t})
                med = lambda xs: statistics.median(xs) if xs else float("nan")  # noqa: E731
                rows.append((size, name, med(p50s), med(p99s), med(thrs), lost, args.runs * lat_count))
                print(f"{size:>9} B  {name:<32} p50 {med(p50s):8.2f} ms  p99 {med(p99s):8.2f} ms  "
                      f"{med(thrs):8.1f} MB/s  lost {lost}/{args.runs * lat_count}", flush=True)
    finally:
        if repair:
            subprocess.run(["ip", "netns", "del", NETNS], stderr=subprocess.DEVNULL)
        shutil.rmtree(tmp, ignore_errors=True)
    print()
    print("| sample | pair | latency p50 | latency p99 | throughput | samples lost |")
    print("|---|---|---|---|---|---|")
    for size, name, p50, p99, thr, lost, total in rows:
        label = f"{size / 1024:.0f} KiB" if size < 1_000_000 else f"{size / 1e6:.1f} MB"
        thr_s = "—" if thr != thr else f"{thr:.0f} MB/s"
        print(f"| {label} | {name} | {p50:.1f} ms | {p99:.1f} ms | {thr_s} | {lost} of {total} |")
    if args.json:
        Path(args.json).write_text(json.dumps(raw))


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "py-pub":
        py_pub(int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]))
    elif len(sys.argv) > 1 and sys.argv[1] == "py-sub":
        py_sub(int(sys.argv[2]), float(sys.argv[3]))
    else:
        main()
