"""Fixtures of the rclpy interop tests: a ROS domain per test, the Rust nodes
as separate processes (stopped at the end of the test, whatever happens), and
an rclpy node with its own context and executor."""
import itertools
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BIN_DIR = Path(os.environ.get("RETRIEVAL_BIN_DIR", REPO / "target" / "debug"))
# Large messages from RustDDS need a receive buffer larger than Fast DDS's default.
os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(REPO / "config" / "fastdds_large_data.xml"))
os.environ.setdefault("RETRIEVAL_CONFIG_DIR", str(REPO / "config"))

_DOMAINS = itertools.count(int(os.environ.get("RETRIEVAL_TEST_DOMAIN_BASE", "40")))

NODES = ["scene_sim", "gus", "image_coordinator", "segmentation", "retrieval_planner", "motion_coordinator"]


@pytest.fixture
def domain_id():
    """A ROS domain of this test alone."""
    d = next(_DOMAINS)
    assert d <= 232, "out of ROS domains"
    return d


class Processes:
    def __init__(self, domain, tmp_path):
        self.domain = domain
        self.tmp = tmp_path
        self.procs = {}

    def start(self, binary, *args, name=None, wrap=None):
        """Starts one node (`wrap`: a function of the command line, e.g. to
        run it on another host, see hosts.py)."""
        exe = BIN_DIR / binary
        assert exe.exists(), f"{exe} is not built (cargo build --workspace)"
        return self._spawn(name or binary, [str(exe), *args], wrap)

    def start_python(self, script, *args, name=None, wrap=None):
        """Starts a Python node of the tests (`tests/python/<script>`) with this
        interpreter, the venv's rclpy."""
        argv = [sys.executable, str(Path(__file__).parent / script), *args]
        return self._spawn(name or Path(script).stem, argv, wrap)

    def _spawn(self, name, argv, wrap):
        """Runs `argv` on this test's domain, its output to `<name>.log`."""
        log = open(self.tmp / f"{name}.log", "w+")
        env = dict(os.environ, ROS_DOMAIN_ID=str(self.domain))
        p = subprocess.Popen(wrap(argv) if wrap else argv, stdout=log, stderr=subprocess.STDOUT, env=env, cwd=REPO)
        self.procs[name] = (p, log)
        return p

    def start_nodes(self, names):
        for n in names:
            self.start(n)

    def log(self, name):
        p, log = self.procs[name]
        log.flush()
        return (self.tmp / f"{name}.log").read_text()

    def stop(self, name, sig=signal.SIGINT, timeout=10.0):
        """Stops one process; returns its exit code."""
        p, log = self.procs[name]
        if p.poll() is None:
            p.send_signal(sig)
            try:
                p.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        log.flush()
        return p.returncode

    def stop_all(self):
        for name in list(self.procs):
            self.stop(name)
            self.procs[name][1].close()


@pytest.hookimpl(hookwrapper=True, tryfirst=True)
def pytest_runtest_makereport(item, call):
    """Keeps each phase's report on the test item, so fixtures can see a failure."""
    outcome = yield
    rep = outcome.get_result()
    setattr(item, f"rep_{rep.when}", rep)


@pytest.fixture
def procs(domain_id, tmp_path, request):
    ps = Processes(domain_id, tmp_path)
    yield ps
    ps.stop_all()
    rep = getattr(request.node, "rep_call", None)
    if rep is not None and rep.failed:
        # The nodes' own logs tell why (pytest shows this with the failure).
        for name in ps.procs:
            text = (ps.tmp / f"{name}.log").read_text(errors="replace").splitlines()
            print(f"----- {name} (exit {ps.procs[name][0].returncode}), last 40 of {len(text)} lines")
            print("\n".join(text[-40:]))


class Ros:
    """An rclpy node in its own context on the test's domain."""

    def __init__(self, domain):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(f"pytest_{domain}", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, predicate, timeout, step=0.05):
        """Spins until predicate() is truthy; returns its last value."""
        end = time.monotonic() + timeout
        value = predicate()
        while not value and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=step)
            value = predicate()
        return value

    def spin_for(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)

    def call(self, client, request, timeout=15.0):
        assert client.wait_for_service(timeout_sec=timeout), f"service {client.srv_name} not available"
        future = client.call_async(request)
        self.spin_until(future.done, timeout)
        assert future.done(), f"no answer from {client.srv_name}"
        return future.result()

    def wait_future(self, future, timeout=15.0):
        self.spin_until(future.done, timeout)
        assert future.done(), "timed out"
        return future.result()

    def node_names(self):
        return {n for n, ns in self.node.get_node_names_and_namespaces()}

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.shutdown(context=self.context)


@pytest.fixture
def ros(domain_id):
    r = Ros(domain_id)
    yield r
    r.close()


def diagnostics_of(msgs, name):
    """The key/values of the newest `/diagnostics` status called `name`
    among the received DiagnosticArrays `msgs`, or None."""
    for arr in reversed(msgs):
        for st in arr.status:
            if st.name == name:
                return {kv.key: kv.value for kv in st.values}
    return None


def reliable(depth=10, transient=False):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE,
    )
