"""Seeded random scenes for the clutter benchmark, after the VGN "packed"
protocol (Breyer et al. 2020) adapted to objects standing on the plane:

- ``isolated``: 5 upright objects well apart (centres at least 8.5 cm apart);
- ``packed``: 5 to 12 upright objects of random superquadric shape (box,
  cylinder, ellipsoid, rounded block), size and yaw, not overlapping, about a
  third of them placed face to face against another (in contact);
- ``tall``: 5 to 8 objects of which 40 % are tall thin ones (radius 1.3-2 cm,
  13-18 cm tall) that need a lateral approach, the others as in ``packed``.

Objects of these lie in the 0.24 m square inside the 0.30 m region the
retrieval scans (the VGN workspace is a 0.30 m cube, objects placed in its
middle); every size is one the PENN hand can close on. Three more families
exercise the region's edge and what cannot be grasped:

- ``spread``: 5 to 8 objects across the table, at least two and about half
  of them straddling the edge of the 0.30 m region the retrieval starts with
  (so its first scan cuts them off), the others inside it, 1 cm apart;
- ``oversized``: one box or rounded block too large for the hand across both
  widths (15-19 cm), named ``bigNN``, among 3 to 6 objects as in ``packed``
  (no forced contacts);
- ``tall_middle``: one or two tall cylinders (15-18 cm, radius 1.5-2.5 cm),
  named ``tallNN``, within 4 cm of the region's centre, where the hand arm
  reaches no lateral approach, among 3 to 6 objects as in ``packed``.

Every object of these lies on the table and reaches into the first region. ``retrieval-scene-gen FAMILY SEED -o FILE.yaml`` writes one as a
scene file the simulator and the demo accept.
"""
from __future__ import annotations

import argparse
import math
import random
import sys
from pathlib import Path

import yaml

FAMILIES = ("isolated", "packed", "tall", "spread", "oversized", "tall_middle")
SHAPES = ("box", "cylinder", "ellipsoid", "rounded_block")
HALF_SQUARE = 0.12
# Half the side of the region a retrieval scans first (the motion
# coordinator's default_region), and of the table, less a margin.
HALF_REGION = 0.15
HALF_TABLE = 0.27
ROUND = ("cylinder", "ellipsoid")


def _corners(o):
    c, s = math.cos(o["yaw"]), math.sin(o["yaw"])
    a1, a2 = o["size"][0], o["size"][1]
    return [(o["x"] + c * u - s * v, o["y"] + s * u + c * v) for u, v in ((a1, a2), (-a1, a2), (-a1, -a2), (a1, -a2))]


def _overlap(a, b, gap=0.0) -> bool:
    """Separating-axis test of the two footprints (oriented rectangles; the
    rectangle bounds every shape), grown by ``gap``."""
    pa, pb = _corners(a), _corners(b)
    for o in (a, b):
        for ang in (o["yaw"], o["yaw"] + math.pi / 2):
            ax = (math.cos(ang), math.sin(ang))
            pr = [p[0] * ax[0] + p[1] * ax[1] for p in pa]
            qr = [p[0] * ax[0] + p[1] * ax[1] for p in pb]
            if max(pr) + gap < min(qr) or max(qr) + gap < min(pr):
                return False
    return True


def _inside(o, half=HALF_SQUARE) -> bool:
    return all(abs(x) <= half and abs(y) <= half for x, y in _corners(o))


def cut_by_region(o, half=HALF_REGION) -> bool:
    """Whether the square region of half side ``half`` (centred on the
    origin) holds part of ``o``'s footprint but not all of it."""
    region = {"x": 0.0, "y": 0.0, "yaw": 0.0, "size": [half, half]}
    return _overlap(o, region) and not _inside(o, half)


def _big(rng, name):
    return {"name": name, "shape": rng.choice(("box", "rounded_block")), "x": 0.0, "y": 0.0,
            "yaw": rng.uniform(-math.pi, math.pi),
            "size": [round(rng.uniform(0.075, 0.095), 4), round(rng.uniform(0.075, 0.095), 4),
                     round(rng.uniform(0.02, 0.04), 4)]}


def _tall_middle(rng, name):
    r = rng.uniform(0.015, 0.025)
    return {"name": name, "shape": "cylinder", "x": 0.0, "y": 0.0, "yaw": 0.0,
            "size": [round(r, 4), round(r, 4), round(rng.uniform(0.075, 0.09), 4)]}


def _straddle(rng, o):
    """Puts ``o`` across the first region's edge: its centre on a random side's
    line, give or take 60 % of its extent, anywhere along that side."""
    along = rng.uniform(-HALF_REGION, HALF_REGION)
    across = rng.choice((-1, 1)) * (HALF_REGION + rng.uniform(-0.6, 0.6) * max(o["size"][:2]))
    o["x"], o["y"] = (across, along) if rng.random() < 0.5 else (along, across)


def _regular(rng, name):
    shape = rng.choice(SHAPES)
    a1, a2 = rng.uniform(0.016, 0.032), rng.uniform(0.016, 0.032)
    if shape in ROUND:
        a2 = a1 if shape == "cylinder" else a2
    return {"name": name, "shape": shape, "x": 0.0, "y": 0.0, "yaw": rng.uniform(-math.pi, math.pi),
            "size": [round(a1, 4), round(a2, 4), round(rng.uniform(0.015, 0.045), 4)]}


def _tall(rng, name):
    r = rng.uniform(0.013, 0.02)
    return {"name": name, "shape": "cylinder", "x": 0.0, "y": 0.0, "yaw": 0.0,
            "size": [round(r, 4), round(r, 4), round(rng.uniform(0.065, 0.09), 4)]}


def generate(family: str, seed: int) -> dict:
    """One scene of ``family`` as the scene file's mapping."""
    if family not in FAMILIES:
        raise ValueError(f"unknown family {family!r} (one of {', '.join(FAMILIES)})")
    rng = random.Random(f"{family}-{seed}")
    n = {"isolated": 5, "packed": rng.randint(5, 12), "tall": rng.randint(5, 8), "spread": rng.randint(5, 8),
         "oversized": rng.randint(4, 7), "tall_middle": 0}[family]
    n_tall = round(0.4 * n) if family == "tall" else 0
    if family == "tall_middle":
        n_tall = rng.randint(1, 2)
        n = n_tall + rng.randint(3, 6)
    placed: list[dict] = []
    for k in range(n):
        name = f"o{k + 1:02d}"
        for _ in range(2000):
            if family == "spread":
                o = _regular(rng, name)
                if k < 2 or rng.random() < 0.4:
                    _straddle(rng, o)
                else:
                    o["x"], o["y"] = rng.uniform(-HALF_SQUARE, HALF_SQUARE), rng.uniform(-HALF_SQUARE, HALF_SQUARE)
                o["x"], o["y"], o["yaw"] = round(o["x"], 4), round(o["y"], 4), round(o["yaw"], 4)
                if _inside(o, HALF_TABLE) and (k >= 2 or cut_by_region(o)) and not any(_overlap(o, b, 0.01) for b in placed):
                    placed.append(o)
                    break
                continue
            if family == "oversized" and k == 0:
                o = _big(rng, f"big{k + 1:02d}")
                o["x"], o["y"] = rng.uniform(-0.08, 0.08), rng.uniform(-0.08, 0.08)
            elif family == "tall_middle" and k < n_tall:
                o = _tall_middle(rng, f"tall{k + 1:02d}")
                o["x"], o["y"] = rng.uniform(-0.04, 0.04), rng.uniform(-0.04, 0.04)
            else:
                o = None
            if o is not None:
                o["x"], o["y"], o["yaw"] = round(o["x"], 4), round(o["y"], 4), round(o["yaw"], 4)
                if _inside(o, HALF_TABLE) and not any(_overlap(o, b, 0.01) for b in placed):
                    placed.append(o)
                    break
                continue
            o = _tall(rng, name) if k < n_tall else _regular(rng, name)
            contact = family == "packed" and placed and rng.random() < 0.35
            if contact:
                # Face to face against a placed object, along one of its axes.
                b = rng.choice(placed)
                o["yaw"] = b["yaw"]
                axis = rng.randrange(2)
                side = rng.choice((-1, 1))
                d = b["size"][axis] + o["size"][axis] + 0.0005
                off = rng.uniform(-0.3, 0.3) * b["size"][1 - axis]
                u, v = (side * d, off) if axis == 0 else (off, side * d)
                c, s = math.cos(b["yaw"]), math.sin(b["yaw"])
                o["x"], o["y"] = b["x"] + c * u - s * v, b["y"] + s * u + c * v
            else:
                o["x"], o["y"] = rng.uniform(-HALF_SQUARE, HALF_SQUARE), rng.uniform(-HALF_SQUARE, HALF_SQUARE)
            gap = 0.085 if family == "isolated" else 0.0
            o["x"], o["y"], o["yaw"] = round(o["x"], 4), round(o["y"], 4), round(o["yaw"], 4)
            if not _inside(o):
                continue
            if family == "isolated":
                ok = all(math.hypot(o["x"] - b["x"], o["y"] - b["y"]) >= gap for b in placed)
            else:
                ok = not any(_overlap(o, b) for b in placed)
            if ok:
                placed.append(o)
                break
        else:
            break  # the square is full: fewer objects
    return {
        "description": f"{family} scene, seed {seed}: {len(placed)} objects (generated by retrieval-scene-gen)",
        "support_plane_z": 0.0,
        "objects": placed,
    }


def write(scene: dict, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    head = yaml.safe_dump({"description": scene["description"]}, width=400).strip()
    lines = [head, f"support_plane_z: {scene['support_plane_z']}", "objects:"]
    for o in scene["objects"]:
        lines.append("  - " + yaml.safe_dump(o, default_flow_style=True, width=400).strip())
    path.write_text("\n".join(lines) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Write a seeded random scene file for the simulator.")
    ap.add_argument("family", choices=FAMILIES)
    ap.add_argument("seed", type=int)
    ap.add_argument("-o", "--output", type=Path, required=True)
    args = ap.parse_args(argv)
    scene = generate(args.family, args.seed)
    write(scene, args.output)
    print(f"{args.output}: {scene['description']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
