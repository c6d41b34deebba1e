"""The cell across hosts (hosts.py): the nodes split over three network
namespaces joined by a bridge, as on three computers (sensing: scene_sim, gus,
image_coordinator; perception: segmentation, retrieval_planner; motion:
motion_coordinator), the rclpy client on a fourth, and every host losing a
share of the UDP packets it sends. The demo retrieval must give the outcome it
gives with every process on one host (run first, in the same session): the
same objects removed, each once, the same true collisions, the client told of
its goal and its result.

Under test: no loss, 2 % and 5 % loss (the lost goal acceptance was fixed
by ros2-client 5, and rclpy's misses of endpoints whose announcements were
repaired out of order by rustdds 18), rclpy joining a cell started over a
lossy network, and a network without multicast crossed by static peers
(ROS_STATIC_PEERS), with the discovery range's cases one by one. More lossy
runs: tests/bench/cell_across_hosts.py."""
import itertools
import json
import os

import pytest

import conftest
import hosts as hosts_mod

pytestmark = pytest.mark.timeout(900)

FAST = "8.0"
PLACEMENT = [
    ("sensing", "scene_sim"),
    ("sensing", "gus"),
    ("sensing", "image_coordinator"),
    ("perception", "segmentation"),
    ("perception", "retrieval_planner"),
    ("motion", "motion_coordinator"),
]
ARGS = {
    "scene_sim": ["--ros-args", "-p", "scene_file:=demo", "-p", f"time_scale:={FAST}"],
    "image_coordinator": ["--ros-args", "-p", f"time_scale:={FAST}"],
    "motion_coordinator": ["--ros-args", "-p", f"time_scale:={FAST}"],
}
DEMO_OBJECTS = 5
HOSTS = ["sensing", "perception", "motion", "client"]


# The scanner's driver apart from the image coordinator: the arms' driver
# (the simulator, with gus beside it for the camera frames) on a host of its own.
SCANNER_APART = [
    ("sensing", "scene_sim"),
    ("sensing", "gus"),
    ("perception", "image_coordinator"),
    ("perception", "segmentation"),
    ("perception", "retrieval_planner"),
    ("motion", "motion_coordinator"),
]


def run_cell(procs, hosts, timeout=420, env=None, meanwhile=None, placement=None):
    """The nodes on their hosts (all on this one when `hosts` is None), the
    client on its own; returns what the client saw. `env`: variables every
    process gets (e.g. ROS_STATIC_PEERS); `meanwhile(client)`: called once
    the client runs (a fault to inject); `placement`: (host, node) pairs
    (default PLACEMENT)."""
    extra = [f"{k}={v}" for k, v in (env or {}).items()]

    def on(host):
        if hosts:
            return lambda argv: hosts.wrap(host, ["env", *extra, *argv])
        return (lambda argv: ["env", *extra, *argv]) if extra else None
    for host, node in placement or PLACEMENT:
        procs.start(node, *ARGS.get(node, []), wrap=on(host))
    client = procs.start_python("remote_retrieve.py", "--timeout", str(timeout), wrap=on("client"))
    if meanwhile is not None:
        meanwhile(client)
    client.wait(timeout=timeout + 120)
    lines = [l for l in procs.log("remote_retrieve").splitlines() if l.startswith("{")]
    assert lines, procs.log("remote_retrieve")
    return json.loads(lines[-1])


def check_complete(out):
    """The client learnt of its goal and its result; every object removed once."""
    assert out["accepted"], out
    r = out["result"]
    assert r is not None, out
    assert r["success"], r
    assert r["objects_removed"] == DEMO_OBJECTS, r
    truth = out["truth"]
    assert truth is not None, out
    removed = truth["removed"]
    assert sorted(removed) == list(range(1, DEMO_OBJECTS + 1)), truth  # each once
    assert truth["objects"] == [], truth


def collisions(out):
    return sorted((c["object"], c["during"]) for c in out["truth"]["collisions"])


@pytest.fixture(scope="module")
def one_host(tmp_path_factory):
    """The reference: the same run with every process on this host."""
    domain = next(conftest._DOMAINS)
    procs = conftest.Processes(domain, tmp_path_factory.mktemp("one_host"))
    try:
        out = run_cell(procs, None)
    finally:
        procs.stop_all()
    print(f"one host: {json.dumps(out)}")
    check_complete(out)
    return out


@pytest.fixture
def hosts(domain_id):
    ok, why = hosts_mod.available()
    if not ok:
        pytest.skip(f"network namespaces: {why}")
    with hosts_mod.Hosts(HOSTS, tag=f"rt{os.getpid() % 1000}d{domain_id}") as h:
        yield h


@pytest.mark.parametrize("loss", [0.0, 0.02, 0.05])
def test_the_demo_across_hosts_with_packet_loss_ends_as_on_one_host(one_host, procs, hosts, loss):
    for h in hosts.names:
        hosts.set_loss(h, loss)
    out = run_cell(procs, hosts)
    print(f"loss {loss:.0%}: {json.dumps(out)}")
    check_complete(out)
    assert collisions(out) == collisions(one_host), (out["truth"], one_host["truth"])
    # The traffic went over the bridge, and the loss was real.
    for h in hosts.names:
        rx, tx = hosts.counters(h)
        assert rx > 0 and tx > 0, (h, rx, tx)
    dropped = sum(hosts.dropped(h) for h in hosts.names)
    assert (dropped > 0) == (loss > 0), dropped


def start_seen_from_rclpy(procs, hosts, tag, timeout):
    """The six nodes started on their hosts and an rclpy graph probe on the
    client's host at once (process names suffixed `tag`); returns, with the
    nodes stopped, what the probe saw: seconds to each node ("seen") and to
    the motion coordinator's action server ready ("action"), None if never
    within `timeout`."""
    nodes = [node for _, node in PLACEMENT]
    for host, node in PLACEMENT:
        procs.start(node, *ARGS.get(node, []), name=f"{node}{tag}", wrap=lambda argv, host=host: hosts.wrap(host, argv))
    name = f"probe{tag}"
    p = procs.start_python("graph_probe.py", *[a for n in nodes for a in ("--expect", n)], "--action",
                           "/retrieve_objects", "--timeout", str(timeout), name=name,
                           wrap=lambda argv: hosts.wrap("client", argv))
    p.wait(timeout=timeout + 60)
    for node in nodes:
        procs.stop(f"{node}{tag}")
    lines = [l for l in procs.log(name).splitlines() if l.startswith("{")]
    assert lines, procs.log(name)
    return json.loads(lines[-1])


def test_a_cell_started_over_a_lossy_network_is_seen_whole_by_an_rclpy_participant(procs, hosts):
    """Every host loses 5 % of the UDP packets it sends. Round after round,
    the six nodes start on their hosts and an rclpy participant on the
    client's host at once; it must see all six nodes and find the motion
    coordinator's action server ready. Our discovery repairs arrive out of
    order when one of their datagrams is lost; before rustdds 18 (INFO_TS on
    every sample) Fast DDS filed such a sample behind its successors and
    never delivered it: 7 of 24 such starts missed a node or the action for
    good (0 of 20 after)."""
    for h in hosts.names:
        hosts.set_loss(h, 0.05)
    for r in range(6):
        out = start_seen_from_rclpy(procs, hosts, f"-{r}", 30)
        print(f"round {r}: {json.dumps(out)}")
        missed = [n for n, t in out["seen"].items() if t is None]
        assert not missed and out["action"] is not None, (r, out)
    assert sum(hosts.dropped(h) for h in hosts.names) > 0


def test_the_demo_across_hosts_without_multicast_discovers_through_static_peers(one_host, procs, hosts):
    """A network without multicast (every host's multicast dropped): every
    process, the rclpy client too, names the other hosts in ROS_STATIC_PEERS,
    as a user would on computers that multicast does not join; the demo ends
    as on one host, and the multicast the nodes sent was really dropped."""
    for h in hosts.names:
        hosts.block_multicast(h)
    peers = ";".join(hosts.addr[h] for h in hosts.names)
    out = run_cell(procs, hosts, env={"ROS_STATIC_PEERS": peers})
    print(f"static peers: {json.dumps(out)}")
    check_complete(out)
    assert collisions(out) == collisions(one_host), (out["truth"], one_host["truth"])
    for h in hosts.names:
        assert hosts.multicast_dropped(h) > 0, h
    assert "static peers" in procs.log("motion_coordinator"), procs.log("motion_coordinator")


def wait_for_stage(procs, client, stage, nth=1, timeout=300):
    """Waits until the client has announced `stage` for the `nth` time."""
    import time
    end = time.monotonic() + timeout
    while time.monotonic() < end and client.poll() is None:
        seen = [l.split(": ", 1)[1] for l in procs.log("remote_retrieve").splitlines() if l.startswith("stage ")]
        if seen.count(stage) >= nth:
            return True
        time.sleep(0.05)
    return False


def check_survived_cut(out, one_host):
    """After a partition: the client learnt of its goal and its result;
    each object removed once, and all of them, or those left with a reason;
    no true collision the one-host run lacks."""
    assert out["accepted"], out
    r = out["result"]
    assert r is not None, out
    truth = out["truth"]
    assert truth is not None, out
    removed = truth["removed"]
    assert len(removed) == len(set(removed)) == r["objects_removed"], (r, truth)
    left = {o["id"] for o in truth["objects"]}
    if r["success"]:
        assert sorted(removed) == list(range(1, DEMO_OBJECTS + 1)), truth
    else:
        assert r["message"], r  # a reason
        assert left, (r, truth)
    assert set(collisions(out)) <= set(collisions(one_host)), (out["truth"], one_host["truth"])


@pytest.mark.parametrize("during,nth", [("executing", 1), ("scanning", 2)])
def test_the_motion_host_cut_off_for_5_s_mid_task_the_task_completes_or_ends_with_a_reason(one_host, procs, hosts,
                                                                                           during, nth):
    """A partition: the motion host (the coordinator) cut off from every other
    host for 5 s, in the middle of the first grasp, and again (another run)
    while the second scan runs. The client, on its own host, must get its
    result; the objects removed are each removed once, those left are
    reported with a reason, and no true collision happens that the same run
    on one host does not have. The coordinator notices the cut: the hand
    arm's joint states go silent (a guarded line in flight is cancelled and
    the attempt ends once the link is back), and it logs the link's return."""
    import time
    cut = {}

    def partition(client):
        assert wait_for_stage(procs, client, during, nth), procs.log("remote_retrieve")
        hosts.partition("motion", True)
        cut["at"] = time.monotonic()
        time.sleep(5.0)
        cut["dropped"] = hosts.dropped("motion")  # before the rules (and counters) go
        hosts.partition("motion", False)

    out = run_cell(procs, hosts, meanwhile=partition)
    print(f"partition during {during}: {json.dumps(out)}; dropped {cut.get('dropped')}")
    assert cut.get("dropped", 0) > 0, cut  # the cut was real
    check_survived_cut(out, one_host)
    # The coordinator noticed the cut (the hand arm's joint states went
    # silent) and the link's return.
    log = procs.log("motion_coordinator")
    assert "the link to its driver is lost" in log, log[-3000:]
    assert "the link to the hand arm's driver is back" in log, log[-3000:]


def test_the_arms_driver_cut_off_for_5_s_mid_scan_the_scan_is_retried_and_the_task_completes(one_host, procs, hosts):
    """A partition of the other side: the arms' driver (the simulator, with
    gus) cut off for 5 s in the middle of the first scan, the image
    coordinator on another host. The image coordinator notices the silence
    of the scanner arm's joint states (`link_timeout`), cancels the line
    (the cancel reaches the driver when the link returns) and scans the
    subscan again once the link is back; the client gets its
    result, each object removed once, or those left with a reason, and no
    true collision the one-host run lacks."""
    import time
    cut = {}

    def partition(client):
        assert wait_for_stage(procs, client, "scanning", 1), procs.log("remote_retrieve")
        # Cut while a line is being scanned: the third line's laser on (a
        # line lasts about 0.5 s). A cut between lines, while the image
        # coordinator waits for GUS's range image, only delays the scan.
        end = time.monotonic() + 60
        while procs.log("scene_sim").count("laser on for set") < 3 and time.monotonic() < end:
            time.sleep(0.01)
        hosts.partition("sensing", True)
        cut["laser_off_before_cut"] = procs.log("scene_sim").count("laser off after")
        time.sleep(5.0)
        cut["dropped"] = hosts.dropped("sensing")
        hosts.partition("sensing", False)

    out = run_cell(procs, hosts, meanwhile=partition, placement=SCANNER_APART)
    print(f"driver cut off mid-scan: {json.dumps(out)}; dropped {cut.get('dropped')}")
    assert cut.get("dropped", 0) > 0, cut
    check_survived_cut(out, one_host)
    # It noticed the cut, and the subscan was scanned again.
    assert cut.get("laser_off_before_cut") == 2, cut
    log = procs.log("image_coordinator")
    assert "the link to the scanner arm's driver is lost" in log, log[-3000:]


def probe(procs, hosts, node_host, probe_host, node_env, probe_env, expect_seen, name, timeout=8.0):
    """Starts gus on `node_host` and an rclpy graph probe on `probe_host`, each
    with its own discovery environment; returns after the probe, with both
    stopped, what the probe saw."""
    def env(e):
        return ["env", *[f"{k}={v}" for k, v in e.items()]]
    procs.start("gus", name=f"gus-{name}", wrap=lambda argv: hosts.wrap(node_host, env(node_env) + argv))
    # Seen cases wait long enough for a lost announcement to be repaired.
    p = procs.start_python("graph_probe.py", "--expect", "gus", "--timeout", str(timeout if not expect_seen else 30),
                           name=f"probe-{name}", wrap=lambda argv: hosts.wrap(probe_host, env(probe_env) + argv))
    p.wait(timeout=60)
    procs.stop(f"gus-{name}")
    lines = [l for l in procs.log(f"probe-{name}").splitlines() if l.startswith("{")]
    assert lines, procs.log(f"probe-{name}")
    return json.loads(lines[-1])["seen"]["gus"]


def test_discovery_range_and_static_peers_are_honoured_as_by_rclpy(procs, hosts):
    """ROS_AUTOMATIC_DISCOVERY_RANGE and ROS_STATIC_PEERS, case by case as in
    Jazzy's table (docs: Improved Dynamic Discovery): an rclpy participant
    sees our node, or does not."""
    sensing, client = hosts.addr["sensing"], hosts.addr["client"]
    # LOCALHOST: not seen from another host, though multicast crosses.
    assert probe(procs, hosts, "sensing", "client", {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}, {},
                 False, "localhost-remote") is None
    # LOCALHOST: seen on the same host.
    assert probe(procs, hosts, "sensing", "sensing", {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}, {},
                 True, "localhost-local") is not None
    # OFF: not seen even on the same host.
    assert probe(procs, hosts, "sensing", "sensing", {"ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF"}, {},
                 False, "off-local") is None
    # From here no multicast crosses between hosts.
    for h in hosts.names:
        hosts.block_multicast(h)
    # SUBNET without peers: not seen (the control: the block works).
    assert probe(procs, hosts, "sensing", "client", {}, {}, False, "subnet-nopeers") is None
    # Our node names the probe's host: seen.
    assert probe(procs, hosts, "sensing", "client", {"ROS_STATIC_PEERS": client}, {},
                 True, "peer-ours") is not None
    # The probe (Fast DDS) names our host: seen.
    assert probe(procs, hosts, "sensing", "client", {}, {"ROS_STATIC_PEERS": sensing},
                 True, "peer-theirs") is not None
    # LOCALHOST with the probe's host as a static peer: seen from there.
    assert probe(procs, hosts, "sensing", "client",
                 {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": client}, {},
                 True, "localhost-peer") is not None
    # OFF ignores its static peers.
    assert probe(procs, hosts, "sensing", "client",
                 {"ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF", "ROS_STATIC_PEERS": client}, {"ROS_STATIC_PEERS": sensing},
                 False, "off-peer") is None
    assert "discovery range LOCALHOST, static peers" in procs.log("gus-localhost-peer")


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_the_hosts_are_removed_when_the_harness_is_interrupted(sig):
    import signal
    import subprocess
    import sys
    import time

    ok, why = hosts_mod.available()
    if not ok:
        pytest.skip(f"network namespaces: {why}")
    tag = f"rt{os.getpid() % 1000}x{sig[3:].lower()}"
    script = (
        "import sys, time; sys.path.insert(0, %r)\n"
        "import hosts\n"
        "with hosts.Hosts(['a', 'b'], tag=%r) as h:\n"
        "    h.set_loss('a', 0.5)\n"
        "    print('up', flush=True)\n"
        "    time.sleep(60)\n"
    ) % (os.path.dirname(__file__), tag)
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "up"
        names = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
        assert f"{tag}-a" in names and f"{tag}-b" in names and f"{tag}-sw" in names, names
        p.send_signal(getattr(signal, sig))
        p.wait(timeout=20)
    finally:
        if p.poll() is None:
            p.kill()
    time.sleep(0.2)
    names = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    assert tag not in names, names
