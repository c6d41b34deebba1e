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
        assert f"[retrieval_launch] {n}: exit status: 0" in out.stderr, out.stderr[-4000:]
    assert "ERROR" not in out.stderr


@pytest.mark.timeout(400)
def test_a_recorded_run_holds_every_scans_outputs_to_the_end(domain_id, tmp_path):
    """`--retrieve --record`: the recording ends with the last scan's outputs
    (the run ends as soon as the coordinator has the last scene, while the
    height map, cloud and plan of that scan are still on their way)."""
    import json
    import sys

    from retrieval_tools.bag import Recording

    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), RETRIEVAL_PYTHON=sys.executable)
    out = tmp_path / "run"
    r = subprocess.run([str(BIN_DIR / "retrieval_launch"), "--config-dir", str(REPO / "config"), "--retrieve",
                        "--scene", "single", "--time-scale", "8", "--out", str(out), "--record"],
                       env=env, capture_output=True, text=True, timeout=360)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    report = json.loads((out / "report.json").read_text())

    def stamps(rec, topic):
        return [(m.header.stamp.sec, m.header.stamp.nanosec) for _, m in rec.decoded(topic)]

    with Recording(out / "recording") as rec:
        sets = [(m.set_id, (m.header.stamp.sec, m.header.stamp.nanosec)) for _, m in rec.decoded("/subscan_sets")]
        scenes = [m.set_id for _, m in rec.decoded("/scene_objects")]
        outputs = {t: stamps(rec, t) for t in ("/scene_objects", "/height_map", "/cloud", "/grasp_plan")}
    assert len(sets) >= 1 + report["rescans"], (sets, report["rescans"])
    assert scenes and scenes[-1] == sets[-1][0], (scenes, sets)
    for set_id, stamp in sets:
        for topic, got in outputs.items():
            assert stamp in got, f"{topic} of subscan set {set_id} (stamp {stamp}) is not in the recording: {got}"
    logs = out / "logs"
    assert "settled in" in (logs / "retrieval-record.log").read_text()
    # A quiet console: the progress and the outcome; each node's log in the run folder.
    console = r.stdout + r.stderr
    assert "[INFO]" not in console and "retrieval-record:" not in console, console
    assert len(console.splitlines()) < 30, console
    assert "object(s) removed" in r.stdout and f"logs in {logs}" in r.stdout, r.stdout
    for n in NODES:
        assert "[INFO]" in (logs / f"{n}.log").read_text(), n
