"""The launcher starts every node as its own process, sees each answer over
DDS, and stops them all cleanly."""
import os
import subprocess

import pytest

from conftest import BIN_DIR, NODES, REPO

pytestmark = pytest.mark.timeout(120)


def test_launcher_starts_all_nodes_and_stops_them_cleanly(domain_id):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    out = subprocess.run([str(BIN_DIR / "retrieval_launch"), "--check", "--config-dir", str(REPO / "config")],
                         env=env, capture_output=True, text=True, timeout=100)
    assert out.returncode == 0, out.stdout + out.stderr
    assert f"6 of 6 nodes alive on ROS domain {domain_id}" in out.stdout
    for n in NODES:
        assert any(line.startswith(n) and line.endswith("alive") for line in out.stdout.splitlines()), out.stdout
        assert f"[retrieval_launch] {n}: exit status: 0" in out.stderr
    assert "ERROR" not in out.stderr
