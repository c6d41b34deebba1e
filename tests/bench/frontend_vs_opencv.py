"""The segmentation front end against OpenCV, side by side on one image.

Builds a synthetic 2-Mpixel tabletop height map (20 boxes and discs, noise
below the 5 mm threshold), writes it as raw float32, times our front end
(threshold, 3 x 3 erosion, 8-connected labelling with areas and windows) with
the Rust example `front_end_timing`, and OpenCV's same steps (cv2.compare,
erode with a clear border, connectedComponentsWithStats with 8-connectivity,
one thread) in this process, in alternating rounds. Checks that both find the
same regions (areas and windows) and prints the medians.

    cargo build --release -p segmentation --example front_end_timing
    python3 -m pip install opencv-python-headless numpy
    python3 tests/bench/frontend_vs_opencv.py
"""
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]


def tabletop(w, h, n, seed):
    rng = np.random.default_rng(seed)
    img = rng.uniform(0, 0.002, size=(h, w)).astype("<f4")
    yy, xx = np.mgrid[0:h, 0:w]
    for k in range(n):
        cx, cy = rng.uniform(0, w), rng.uniform(0, h)
        rx, ry = rng.uniform(0.02, 0.06) * w, rng.uniform(0.02, 0.06) * h
        top = rng.uniform(0.01, 0.15)
        inside = (np.abs(xx - cx) <= rx) & (np.abs(yy - cy) <= ry)
        if k % 2:
            inside &= ((xx - cx) / rx) ** 2 + ((yy - cy) / ry) ** 2 <= 1.0
        img[inside] = top
    return img


def ours(exe, path, w, h, repeats):
    out = subprocess.run([str(exe), path, str(w), str(h), str(repeats)], check=True, capture_output=True, text=True).stdout.splitlines()
    head = out[0].split()
    regions = sorted(tuple(int(x) for x in line.split()[1:]) for line in out[1:])
    return float(head[3]), regions


def opencv(cv2, img, algo, repeats):
    kernel = np.ones((3, 3), np.uint8)
    t = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        mask = cv2.compare(img, 0.005, cv2.CMP_GT)
        mask = cv2.erode(mask, kernel, borderType=cv2.BORDER_CONSTANT, borderValue=0)
        n, _, stats, _ = cv2.connectedComponentsWithStatsWithAlgorithm(mask, 8, cv2.CV_32S, algo)
        t.append((time.perf_counter() - t0) * 1e3)
    # (area, min x, min y, max x, max y), as the Rust side prints them.
    regions = sorted(
        (int(a), int(x), int(y), int(x + bw - 1), int(y + bh - 1)) for x, y, bw, bh, a in stats[1:]
    )
    return float(np.median(t)), regions


def main():
    import argparse

    import cv2

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7, help="alternating rounds of both (default 7)")
    ap.add_argument("--repeats", type=int, default=30, help="calls timed per round (default 30)")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    w = h = 1448
    img = tabletop(w, h, 20, 5)
    exe = REPO / "target" / "release" / "examples" / "front_end_timing"
    if not exe.exists():
        sys.exit(f"{exe} is missing: cargo build --release -p segmentation --example front_end_timing")
    rows = {"ours": [], "OpenCV default": [], "OpenCV BBDT": []}
    with tempfile.NamedTemporaryFile(suffix=".f32") as f:
        f.write(img.tobytes())
        f.flush()
        for _ in range(args.rounds):
            ms, mine = ours(exe, f.name, w, h, args.repeats)
            rows["ours"].append(ms)
            for algo, name in [(cv2.CCL_DEFAULT, "OpenCV default"), (cv2.CCL_BBDT, "OpenCV BBDT")]:
                ms, theirs = opencv(cv2, img, algo, args.repeats)
                rows[name].append(ms)
                if theirs != mine:
                    sys.exit(f"{name} finds other regions: {len(theirs)} against our {len(mine)}")
    print(
        f"{w} x {h} float32 tabletop, threshold 5 mm, 3x3 erosion, 8-connected labelling with stats, one thread;"
        f" {args.rounds} alternating rounds of {args.repeats} calls, the median of the round medians;"
        f" the same {len(mine)} regions (areas and windows) from both:"
    )
    for name, ms in rows.items():
        runs = " ".join(f"{m:.2f}" for m in ms)
        print(f"  {name:16s} {float(np.median(ms)):7.2f} ms   (rounds: {runs})")


if __name__ == "__main__":
    main()
