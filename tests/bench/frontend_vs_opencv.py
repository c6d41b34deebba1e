"""The segmentation front end against OpenCV, side by side on one image.

Builds a synthetic 2-Mpixel tabletop height map (20 boxes and discs, noise
below the 5 mm threshold), writes it as raw float32, times our front end
(threshold, 3 x 3 erosion, 8-connected labelling with areas and windows) with
the Rust example `front_end_timing`, and OpenCV's same steps (threshold,
erode, connectedComponentsWithStats with 8-connectivity, one thread) in this
process. Prints both medians and the region counts.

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


def main():
    import cv2

    cv2.setNumThreads(1)
    w = h = 1448
    img = tabletop(w, h, 20, 5)
    exe = REPO / "target" / "release" / "examples" / "front_end_timing"
    if not exe.exists():
        sys.exit(f"{exe} is missing: cargo build --release -p segmentation --example front_end_timing")
    with tempfile.NamedTemporaryFile(suffix=".f32") as f:
        f.write(img.tobytes())
        f.flush()
        out = subprocess.run([str(exe), f.name, str(w), str(h), "30"], check=True, capture_output=True, text=True).stdout.split()
    ours_regions, ours_ms = int(out[1]), float(out[3])
    kernel = np.ones((3, 3), np.uint8)
    times = {}
    for algo, name in [(cv2.CCL_DEFAULT, "default"), (cv2.CCL_BBDT, "BBDT")]:
        t = []
        for _ in range(30):
            t0 = time.perf_counter()
            mask = (img > 0.005).astype(np.uint8)
            mask = cv2.erode(mask, kernel)
            n, _, stats, _ = cv2.connectedComponentsWithStatsWithAlgorithm(mask, 8, cv2.CV_32S, algo)
            t.append((time.perf_counter() - t0) * 1e3)
        times[name] = (float(np.median(t)), n - 1)
    print(f"{w} x {h} float32 tabletop, threshold 5 mm, 3x3 erosion, 8-connected labelling with stats, one thread:")
    print(f"  ours                      {ours_ms:7.2f} ms  {ours_regions} regions")
    for name, (ms, n) in times.items():
        print(f"  OpenCV ({name:7s})         {ms:7.2f} ms  {n} regions")


if __name__ == "__main__":
    main()
