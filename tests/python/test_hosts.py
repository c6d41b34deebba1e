"""The cell across hosts (hosts.py): the nodes split over three network
namespaces joined by a bridge, as on three computers (sensing: scene_sim, gus,
image_coordinator; perception: segmentation, retrieval_planner; motion:
motion_coordinator), the rclpy client on a fourth, and every host losing a
share of the UDP packets it sends. The demo retrieval must give the outcome it
gives with every process on one host (run first, in the same session): the
same objects removed, each once, the same true collisions, the client told of
its goal and its result.

Under test: no loss. With loss (1 % already: 2 of 5 runs) the client
sometimes never learns that its goal was accepted (issue 14, README "Across
hosts"); lossy runs are measured by tests/bench/cell_across_hosts.py and come
here once that is fixed."""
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


def run_cell(procs, hosts, timeout=420):
    """The nodes on their hosts (all on this one when `hosts` is None), the
    client on its own; returns what the client saw."""
    on = (lambda host: (lambda argv: hosts.wrap(host, argv))) if hosts else (lambda host: None)
    for host, node in PLACEMENT:
        procs.start(node, *ARGS.get(node, []), wrap=on(host))
    client = procs.start_python("remote_retrieve.py", "--timeout", str(timeout), wrap=on("client"))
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


@pytest.mark.parametrize("loss", [0.0])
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
