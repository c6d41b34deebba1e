"""Re-creates the recorded test sets in tests/data from the simulator (run
with the venv's Python after a release build):

    .venv-ros/bin/python tests/data/make_recordings.py [NAME ...]

- single_scan: the "single" scene scanned once (one subscan, fast, so the
  file stays small): /subscan_sets, the scan's feedback and the simulator's
  ground truth (/scene_sim/ground_truth).
- cluster_scene: the 12-object "cluster" scene scanned and segmented: the
  ground truth, /scene_objects and the planner's /grasp_plan for them.

Each is a rosbag2 recording (MCAP, zstd) made by retrieval-record; the
nodes run on a private ROS domain and are stopped at the end.
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("RETRIEVAL_BIN_DIR", REPO / "target" / "release"))
PY = sys.executable
DOMAIN = os.environ.get("RETRIEVAL_DATA_DOMAIN", "97")

SETS = {
    "single_scan": {
        "scene": "single",
        "nodes": ["scene_sim", "gus", "image_coordinator"],
        "topics": ["/subscan_sets", "/scene_sim/ground_truth", "/scan_region/_action/feedback"],
        "goal": "{length_x: 0.09, length_y: 0.1, directions: 1, rows: 1, cols: 1, scan_velocity: 0.1, "
                "world_from_region: {orientation: {w: 1.0}}}",
    },
    "cluster_scene": {
        "scene": "cluster",
        "nodes": ["scene_sim", "gus", "image_coordinator", "segmentation", "retrieval_planner"],
        "topics": ["/scene_objects", "/grasp_plan", "/scene_sim/ground_truth"],
        "goal": "{length_x: 0.3, length_y: 0.3, directions: 2, scan_velocity: 0.08, "
                "world_from_region: {orientation: {w: 1.0}}}",
    },
}


def run(name: str, spec: dict) -> None:
    out = REPO / "tests" / "data" / name
    if out.exists():
        shutil.rmtree(out)
    env = dict(os.environ, ROS_DOMAIN_ID=DOMAIN, RETRIEVAL_CONFIG_DIR=str(REPO / "config"),
               FASTRTPS_DEFAULT_PROFILES_FILE=str(REPO / "config" / "fastdds_large_data.xml"))
    procs = []
    try:
        for n in spec["nodes"]:
            args = [str(BIN / n)]
            if n == "scene_sim":
                args += ["--ros-args", "-p", f"scene_file:={spec['scene']}", "-p", "time_scale:=10.0"]
            elif n == "image_coordinator":
                args += ["--ros-args", "-p", "time_scale:=10.0"]
            procs.append(subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
            time.sleep(0.3)
        rec = subprocess.Popen([PY, "-m", "retrieval_tools.record", "-o", str(out), "--topics", *spec["topics"]], env=env)
        procs.append(rec)
        time.sleep(3.0)
        subprocess.run([PY, "-m", "retrieval_tools.inspector", "--timeout", "60", "send-goal", "/scan_region", spec["goal"]],
                       env=env, check=True, timeout=300)
        time.sleep(5.0)  # segmentation and planning, then the latched messages
        rec.send_signal(signal.SIGINT)
        rec.wait(timeout=30)
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()
    size = sum(f.stat().st_size for f in out.iterdir())
    print(f"{name}: {size / 1024:.0f} KiB in {out.relative_to(REPO)}")


if __name__ == "__main__":
    for name in sys.argv[1:] or list(SETS):
        run(name, SETS[name])
