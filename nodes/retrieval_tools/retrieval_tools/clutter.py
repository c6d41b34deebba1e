"""The clutter-removal benchmark: the full retrieval on seeded random scenes
(see :mod:`retrieval_tools.scenes`), through the real node graph (every node
its own process over DDS, started by ``retrieval_launch`` for each round),
the full system and its ablations, with a markdown and PNG report.

    retrieval-clutter-bench [--quick | --full] [-o DIR] [--families F ...]
                            [--ablations A ...] [--scenes N] [--time-scale X]

A round is one scene: it ends as VGN's do, when the table is clear, when no
grasp is found, or after two unsuccessful attempts in a row (the motion
coordinator's ``stop_after_failures: 2``). What really happened comes from
the simulator's truth log (objects removed at the drop-off, true collisions
with objects other than the target), the attempts and the time per stage from
the motion coordinator's ``report.json``, the GUS and fitting times from the
nodes' logs.

Metrics per family and ablation: grasp success rate (successful attempts /
attempts), declutter rate (objects removed / objects placed), true
collisions, anomalies and rescans per round, and the time per stage per round
(median and 90th percentile).
"""
from __future__ import annotations

import argparse
import functools
import json
import math
import os
import re
import signal
import statistics
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import yaml

from .scenes import FAMILIES, cut_by_region, generate, write

REPO = Path(__file__).resolve().parents[3]

ABLATIONS = {
    "full": [],
    "random_order_top_only": ["retrieval_planner:ordering:=random", "retrieval_planner:lateral_approaches:=false"],
    "no_collision_screening": ["retrieval_planner:collision_screening:=false"],
    "no_lateral": ["retrieval_planner:lateral_approaches:=false"],
    "no_split": ["segmentation:split_touching:=false"],
    # The hand arm's free moves unscreened against the scene (as before issue 17).
    "unscreened_motions": ["motion_coordinator:screen_motions:=false"],
    # No pushes to singulate (as before issue 17): a boxed-in scene ends the round.
    "no_pushes": ["retrieval_planner:push.enabled:=false"],
    # The full system in the physical world whatever the run's `--world`:
    # with `--world geometric`, the two worlds side by side in one run.
    "physical_world": ["scene_sim:physics.enabled:=true", "retrieval_planner:push.enabled:=true"],
}
# The simulator's world of every round (`--world`); an ablation that names
# the world itself (`physical_world`) overrides it.
# The geometric world moves nothing the hand sweeps against: no pushes there.
WORLDS = {"geometric": ["scene_sim:physics.enabled:=false", "retrieval_planner:push.enabled:=false"],
          "physical": ["scene_sim:physics.enabled:=true"]}


def round_params(world: str, ablation: str) -> list:
    """The `--param` values of a round: the world's, then the ablation's (which win on the same key)."""
    keys = {p.split(":=")[0] for p in ABLATIONS[ablation]}
    return [p for p in WORLDS[world] if p.split(":=")[0] not in keys] + ABLATIONS[ablation]
STAGES = ("scanning", "gus", "segmentation", "fitting", "planning", "motion")


@dataclass
class Round:
    ablation: str
    family: str
    seed: int
    placed: int
    removed: int = 0
    attempts: int = 0
    successes: int = 0
    collisions: int = 0
    anomalies: int = 0
    rescans: int = 0
    outcomes: dict = field(default_factory=dict)
    left: list = field(default_factory=list)
    verdict: str = ""
    stages: dict = field(default_factory=dict)
    wall: float = 0.0
    error: str = ""
    # Times the region grew to see an object whole.
    looks: int = 0
    # Objects the first region cuts off, and of them removed.
    cut: int = 0
    cut_removed: int = 0
    # Objects too large for the hand (``bigNN``), of them touched by the
    # robot (truth: collision or contact), and reasons "too large" given.
    oversized: int = 0
    oversized_touched: int = 0
    too_large_reasons: int = 0
    # Tall objects in the middle (``tallNN``), and of them removed.
    tall_middle: int = 0
    tall_middle_removed: int = 0
    # Physical events of the simulator's truth: held objects dropped before
    # the release, objects (not held) moved or toppled by a hand motion,
    # objects fallen off the table without being released there.
    dropped: int = 0
    moved: int = 0
    toppled: int = 0
    fell_off: int = 0
    # The true collisions as (what struck: hand, arm or carried object; peak force, newtons, or None
    # where the world gives none).
    collision_detail: list = field(default_factory=list)
    # Pushes to singulate: made, of them finished (succeeded), and pushed
    # objects removed later in the round (what the pushes gained).
    pushes: int = 0
    pushes_done: int = 0
    pushed_removed: int = 0
    # The pushes' intended contacts (a push's hand contact with its object,
    # within the push's window), not counted in ``collisions``; and the
    # pushed objects' intended moves, not counted in ``moved``.
    intended_contacts: int = 0
    pushed_moves: int = 0


def collision_detail(truth: dict, pushes=()) -> list:
    """(what struck: hand, arm or carried object; peak force or None) of each unintended true collision of a
    truth log (``pushes``: the report's, whose intended contacts are left out)."""
    return [("carried object" if "carried object" in e["during"] else "arm" if "by the arm" in e["during"] else "hand",
             e.get("force")) for e in truth.get("collisions", []) if not intended(e, pushes)]


def intended(e: dict, pushes) -> bool:
    """Whether the truth's contact ``e`` is a push's intended one: the hand (not the arm, not a carried object)
    on a pushed object, every span of the contact within the window of a push of that object (the motion
    coordinator's rule, `report::split_contacts`)."""
    if "by the arm" in e["during"] or "carried object" in e["during"]:
        return False
    spans = e.get("episodes") or []
    return bool(spans) and all(any(p.get("true_object_id") == e["object"] and p["window"][0] <= a and b <= p["window"][1]
                                   for p in pushes) for a, b in spans)


def intended_move(m: dict, pushes) -> bool:
    """Whether the truth's move ``m`` is of an object a push moved (the pushed one or one it pushed along, by
    their true ids), at the end of a motion within that push's window."""
    return any(m["object"] in [p.get("true_object_id"), *p.get("true_along_ids", [])]
               and p["window"][0] <= m.get("at", -1.0) <= p["window"][1] + 0.5 for p in pushes)


def _ms(log: str, pattern: str) -> float:
    return sum(float(m) for m in re.findall(pattern, log)) / 1e3


def _stop_group(proc: subprocess.Popen) -> None:
    """SIGTERM to the launcher's process group (it stops its nodes), SIGKILL after 15 s."""
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    except ProcessLookupError:
        pass


def round_dir(out: Path, ablation: str, family: str, seed: int) -> Path:
    """The folder of one round's scene, logs, figures and numbers."""
    return out / "rounds" / ablation / f"{family}-{seed:03d}"


def run_round(ablation, family, seed, out: Path, time_scale: float, domain: int, timeout: float, bin_dir: Path,
              world: str = "geometric") -> Round:
    scene = generate(family, seed)
    d = round_dir(out, ablation, family, seed)
    d.mkdir(parents=True, exist_ok=True)
    scene_file = d / "scene.yaml"
    write(scene, scene_file)
    truth = d / "truth.json"
    r = Round(ablation, family, seed, placed=len(scene["objects"]))
    cmd = [str(bin_dir / "retrieval_launch"), "--retrieve", "--scene", str(scene_file), "--out", str(d),
           "--time-scale", str(time_scale), "--param", "motion_coordinator:stop_after_failures:=2",
           "--param", f"scene_sim:truth_file:={truth}"]
    for p in round_params(world, ablation):
        cmd += ["--param", p]
    if ablation.startswith("random"):
        cmd += ["--param", f"retrieval_planner:order_seed:={seed}"]
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), RETRIEVAL_CONFIG_DIR=str(REPO / "config"))
    started = time.monotonic()
    with open(d / "launch.log", "w") as log:
        # The launcher and its nodes in a process group of their own: a round
        # that times out, or a benchmark interrupted, stops all of them (no
        # node is left running on a domain a later round uses).
        proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            r.error = f"round timed out after {timeout:.0f} s"
            _stop_group(proc)
        except BaseException:
            _stop_group(proc)
            raise
    r.wall = time.monotonic() - started
    # The launcher's console, and the nodes' logs it keeps in the run folder.
    text = "\n".join(f.read_text(errors="replace") for f in [d / "launch.log", *sorted((d / "logs").glob("*.log"))])
    try:
        rep = json.loads((d / "report.json").read_text())
        tl = json.loads(truth.read_text())
    except (OSError, ValueError) as e:
        r.error = r.error or f"no report: {e}"
        return r
    pushes = rep.get("pushes", [])
    r.removed = len(tl.get("removed", []))
    moves = tl.get("moved", [])
    r.pushed_moves = sum(intended_move(m, pushes) for m in moves)
    r.dropped, r.moved = len(tl.get("dropped", [])), len(moves) - r.pushed_moves
    r.toppled, r.fell_off = len(tl.get("toppled", [])), len(tl.get("fell_off", []))
    r.intended_contacts = sum(intended(e, pushes) for e in tl.get("collisions", []))
    r.collisions = len(tl.get("collisions", [])) - r.intended_contacts
    r.collision_detail = collision_detail(tl, pushes)
    r.pushes = len(pushes)
    r.pushes_done = sum(p["outcome"] == "succeeded" for p in pushes)
    r.pushed_removed = len({i for p in pushes for i in [p.get("true_object_id"), *p.get("true_along_ids", [])]}
                           & set(tl.get("removed", [])))
    # The simulator numbers the scene file's objects from 1.
    objects = {i + 1: o for i, o in enumerate(scene["objects"])}
    removed = set(tl.get("removed", []))
    touched = {e["object"] for e in tl.get("collisions", []) + tl.get("target_contacts", [])}
    cut = [i for i, o in objects.items() if cut_by_region(o)]
    big = [i for i, o in objects.items() if o["name"].startswith("big")]
    tall = [i for i, o in objects.items() if o["name"].startswith("tall")]
    r.cut, r.cut_removed = len(cut), len(removed.intersection(cut))
    r.oversized, r.oversized_touched = len(big), len(touched.intersection(big))
    r.tall_middle, r.tall_middle_removed = len(tall), len(removed.intersection(tall))
    r.attempts = len(rep["attempts"])
    r.successes = sum(1 for a in rep["attempts"] if a["outcome"] == "succeeded")
    for a in rep["attempts"]:
        r.outcomes[a["outcome"]] = r.outcomes.get(a["outcome"], 0) + 1
    r.anomalies = rep["anomalies"]
    r.rescans = rep["rescans"]
    r.looks = len(rep.get("looks", []))
    r.left = [why for _, why in rep.get("left", [])]
    r.too_large_reasons = sum("too large" in why for why in r.left)
    r.verdict = rep.get("verdict", "")
    scan, seg, plan, motion = rep["stage_seconds"]
    gus = _ms(text, r"processing ([0-9.]+) ms")
    merge = _ms(text, r"merge ([0-9.]+) ms") + _ms(text, r"regions ([0-9.]+) ms")
    fitting = _ms(text, r"fitting ([0-9.]+) ms")
    r.stages = {"scanning": scan, "gus": gus, "segmentation": merge, "fitting": fitting,
                "planning": plan, "motion": motion}
    return r


@functools.lru_cache(maxsize=None)
def planner_parameters(config: Path = REPO / "config" / "retrieval_planner.yaml"):
    """The planner's configured parameters (its ``ros__parameters``)."""
    return yaml.safe_load(config.read_text())["retrieval_planner"]["ros__parameters"]


def hand_geometry():
    """(finger thickness, finger width, tight opening) of the planner's configuration, metres."""
    p = planner_parameters()
    return p["hand"]["finger_thickness"], p["hand"]["finger_width"], p["tight_clearance"]


SQUARENESS = {"box": 0.1, "cylinder": 1.0, "ellipsoid": 1.0, "sphere": 1.0, "rounded_block": 0.4}


def _inside_true(o, x, y) -> bool:
    e = o.get("e2", SQUARENESS.get(o["shape"], 1.0))
    c, s = math.cos(o["yaw"]), math.sin(o["yaw"])
    dx, dy = x - o["x"], y - o["y"]
    u, v = c * dx + s * dy, -s * dx + c * dy
    return abs(u / o["size"][0]) ** (2 / e) + abs(v / o["size"][1]) ** (2 / e) <= 1.0


ROUND_E2 = 0.8  # the planner's least horizontal squareness of a round cross-section
ROUND_TURN_DEG = 15  # the planner's step of the turns it tries on a round cross-section


def boxed_in(o, others) -> bool:
    """Whether the true geometry leaves ``o`` no pair of opposite sides a
    finger can reach: along each closing direction the planner tries (the
    object's two horizontal axes; for a round cross-section, as the planner
    does, every ``ROUND_TURN_DEG`` degrees), the band a finger sweeps on one
    side or the other (the finger's thickness plus the planner's tight
    opening out from the side, the finger's width across) reaches into a
    neighbour."""
    thickness, width, opening = hand_geometry()
    a, b = o["size"][0], o["size"][1]
    e2 = o.get("e2", SQUARENESS.get(o["shape"], 1.0))
    # About as wide as long: the planner's hand.spherical_aspect.
    round_ = e2 >= ROUND_E2 and max(a, b) <= planner_parameters()["hand"]["spherical_aspect"] * min(a, b)
    turns = range(0, 180, ROUND_TURN_DEG) if round_ else (0, 90)

    def blocked(ux, uy, half, side):
        px, py = -uy, ux
        bands = ((half + (thickness + opening) * i / 8, width * (j / 4 - 0.5))
                 for i in range(9) for j in range(5))
        return any(_inside_true(q, o["x"] + side * t * ux + l * px, o["y"] + side * t * uy + l * py)
                   for t, l in bands for q in others)

    for turn in turns:
        t = math.radians(turn)
        ux, uy = math.cos(o["yaw"] + t), math.sin(o["yaw"] + t)
        # The outline's half extent along the turned direction (an
        # ellipse's radius there; a box's half sizes on its axes).
        half = a * b / math.hypot(b * math.cos(t), a * math.sin(t))
        if not (blocked(ux, uy, half, 1) or blocked(ux, uy, half, -1)):
            return False
    return True


def left_facts(d: Path):
    """A round folder's scene objects, truth log, the objects left on the table and the names of those the true
    geometry boxes in among them; None when the folder lacks them."""
    try:
        scene = yaml.safe_load((d / "scene.yaml").read_text())
        tl = json.loads((d / "truth.json").read_text())
    except (OSError, ValueError, yaml.YAMLError):
        return None
    on_table = {o["name"] for o in tl.get("objects", [])}
    left = [o for o in scene["objects"] if o["name"] in on_table]
    boxed = {o["name"] for o in left if boxed_in(o, [q for q in left if q is not o])}
    return scene["objects"], tl, left, boxed


def boxed_in_left(d: Path, facts=None):
    """(objects left, of which boxed in among the objects left) of a round's folder (``facts``: its
    `left_facts`, when already read)."""
    facts = facts if facts is not None else left_facts(d)
    if facts is None:
        return 0, 0
    _, _, left, boxed = facts
    return len(left), len(boxed)


LOST_EVENTS = ("fell off", "dropped", "toppled", "pushed", "boxed in", "other")


def lost_by_event(d: Path, facts=None) -> dict:
    """Each object of a round that was not removed, counted under the first physical event of the truth that
    explains it: it fell off the table, was dropped from the hand, toppled, was pushed (moved by a hand motion),
    is boxed in by the objects left, or none of these ("other": the coordinator's reason is in the report).
    ``facts``: the folder's `left_facts`, when already read."""
    facts = facts if facts is not None else left_facts(d)
    if facts is None:
        return {}
    objects, tl, _, boxed = facts
    removed = set(tl.get("removed", []))
    ids = lambda key: {e["object"] for e in tl.get(key, [])}
    fell, dropped, toppled, moved = ids("fell_off"), ids("dropped"), ids("toppled"), ids("moved")
    out = {}
    # The simulator numbers the scene file's objects from 1.
    for i, o in enumerate(objects, start=1):
        if i in removed:
            continue
        if i in fell:
            k = "fell off"
        elif i in dropped:
            k = "dropped"
        elif i in toppled:
            k = "toppled"
        elif i in moved:
            k = "pushed"
        elif o["name"] in boxed:
            k = "boxed in"
        else:
            k = "other"
        out[k] = out.get(k, 0) + 1
    return out


def pct(v, q):
    if not v:
        return float("nan")
    v = sorted(v)
    return v[min(len(v) - 1, max(0, round(q * (len(v) - 1))))]


def summarise(rounds):
    out = {}
    for r in rounds:
        out.setdefault((r.ablation, r.family), []).append(r)
    rows = []
    for (ab, fam), rs in sorted(out.items(), key=lambda kv: (list(ABLATIONS).index(kv[0][0]), kv[0][1])):
        ok = [r for r in rs if not r.error]
        att = sum(r.attempts for r in ok)
        rows.append({
            "ablation": ab, "family": fam, "rounds": len(rs), "failed_rounds": len(rs) - len(ok),
            "placed": sum(r.placed for r in ok), "removed": sum(r.removed for r in ok),
            "attempts": att, "successes": sum(r.successes for r in ok),
            "gsr": sum(r.successes for r in ok) / att if att else float("nan"),
            "dr": sum(r.removed for r in ok) / max(1, sum(r.placed for r in ok)),
            "collisions_per_round": statistics.mean([r.collisions for r in ok]) if ok else float("nan"),
            "anomalies_per_round": statistics.mean([r.anomalies for r in ok]) if ok else float("nan"),
            "rescans_per_round": statistics.mean([r.rescans for r in ok]) if ok else float("nan"),
            "pushes_per_round": statistics.mean([r.pushes for r in ok]) if ok else float("nan"),
            "pushes": sum(r.pushes for r in ok), "pushes_done": sum(r.pushes_done for r in ok),
            "pushed_removed": sum(r.pushed_removed for r in ok),
            "intended_per_round": statistics.mean([r.intended_contacts for r in ok]) if ok else float("nan"),
        })
    return rows


def report(rounds, out: Path, settings: str) -> Path:
    rows = summarise(rounds)
    lines = ["# Clutter-removal benchmark", "", settings, "",
             "Every round runs the whole node graph over DDS (`retrieval_launch --retrieve`). "
             "GSR = successful attempts / attempts; DR = objects removed / objects placed; "
             "collisions are the unintended contacts: true collisions of the robot with objects other than its grasp's "
             "target (the simulator's truth), less the intended contacts of the pushes to singulate (the hand on the "
             "push's object within the push's window), counted apart.", "",
             "| ablation | family | rounds | objects | removed | DR | attempts | GSR | collisions / round | anomalies / round | rescans / round "
             "| pushes / round | intended contacts / round |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for x in rows:
        lines.append(f"| {x['ablation']} | {x['family']} | {x['rounds']}{' (' + str(x['failed_rounds']) + ' failed)' if x['failed_rounds'] else ''} "
                     f"| {x['placed']} | {x['removed']} | {100 * x['dr']:.1f} % | {x['attempts']} | {100 * x['gsr']:.1f} % "
                     f"| {x['collisions_per_round']:.2f} | {x['anomalies_per_round']:.2f} | {x['rescans_per_round']:.2f} "
                     f"| {x['pushes_per_round']:.2f} | {x['intended_per_round']:.2f} |")
    if any(x["pushes"] for x in rows):
        lines += ["", "Pushes to singulate: made, finished, and what they gained (objects pushed that the round "
                  "then removed):", "", "| ablation | family | pushes | finished | pushed objects removed later |",
                  "|---|---|---|---|---|"]
        for x in rows:
            if x["pushes"]:
                lines.append(f"| {x['ablation']} | {x['family']} | {x['pushes']} | {x['pushes_done']} | {x['pushed_removed']} |")
    ok = [r for r in rounds if not r.error]
    lines += ["", "## Time per stage per round (seconds, full system)", "",
              "| family | " + " | ".join(f"{s} median | {s} p90" for s in STAGES) + " |",
              "|---|" + "---|" * (2 * len(STAGES))]
    for fam in FAMILIES:
        rs = [r for r in ok if r.family == fam and r.ablation == "full"]
        if rs:
            cells = []
            for s in STAGES:
                v = [r.stages.get(s, 0.0) for r in rs]
                cells += [f"{pct(v, 0.5):.2f}", f"{pct(v, 0.9):.2f}"]
            lines.append(f"| {fam} | " + " | ".join(cells) + " |")
    lines += ["", "(Scanning is wall time of the simulated scans at the benchmark's time scale, GUS included; "
              "GUS is its processing time alone; segmentation is the merge, threshold and labelling.)", "",
              "## Where it falls short", "",
              "| ablation | family | attempts by outcome | objects left, by reason | rounds ended by |", "|---|---|---|---|---|"]
    groups = {}
    for r in ok:
        g = groups.setdefault((r.ablation, r.family), {"out": {}, "left": {}, "end": {}})
        for k, v in r.outcomes.items():
            g["out"][k] = g["out"].get(k, 0) + v
        for why in r.left:
            key = re.sub(r"[0-9]+(\.[0-9]+)?", "N", why)[:70]
            g["left"][key] = g["left"].get(key, 0) + 1
        end = re.sub(r"\([0-9]+ s\)", "", r.verdict).strip()
        end = re.sub(r"[0-9]+", "N", end)
        g["end"][end] = g["end"].get(end, 0) + 1
    fmt = lambda d: "; ".join(f"{k}: {v}" for k, v in sorted(d.items(), key=lambda kv: -kv[1])) or "–"
    for (ab, fam), g in sorted(groups.items(), key=lambda kv: (list(ABLATIONS).index(kv[0][0]), kv[0][1])):
        lines.append(f"| {ab} | {fam} | {fmt(g['out'])} | {fmt(g['left'])} | {fmt(g['end'])} |")
    # Each round folder's objects left and boxed in, read and tested once for both tables below.
    dirs = {(r.ablation, r.family, r.seed): round_dir(out, r.ablation, r.family, r.seed) for r in ok}
    facts = {k: left_facts(d) for k, d in dirs.items()}
    boxed = {}
    for r in ok:
        k = (r.ablation, r.family, r.seed)
        n, b = boxed_in_left(dirs[k], facts[k])
        t = boxed.setdefault((r.ablation, r.family), [0, 0, 0])
        t[0] += n
        t[1] += b
        t[2] += bool(n)
    if any(t[0] for t in boxed.values()):
        thickness, _, opening = hand_geometry()
        lines += ["", "Objects left that the true geometry boxes in (each closing direction the planner tries, the "
                  f"two horizontal axes and, for a round cross-section, every {ROUND_TURN_DEG} degrees, has a "
                  "neighbour left on one side or the other within a finger's thickness plus the tight opening, "
                  f"{1e3 * (thickness + opening):.0f} mm: no collision-free top grasp exists for this hand):", "",
                  "| ablation | family | rounds with objects left | objects left | of them boxed in |", "|---|---|---|---|---|"]
        for (ab, fam), (n, b, rr) in sorted(boxed.items(), key=lambda kv: (list(ABLATIONS).index(kv[0][0]), kv[0][1])):
            if n:
                lines.append(f"| {ab} | {fam} | {rr} | {n} | {b} |")
    edge = {}
    for r in ok:
        t = edge.setdefault((r.ablation, r.family), [0] * 8)
        for k, v in enumerate((r.looks, r.cut, r.cut_removed, r.oversized, r.oversized_touched, r.too_large_reasons,
                               r.tall_middle, r.tall_middle_removed)):
            t[k] += v
    if any(t[1] or t[3] or t[6] for t in edge.values()):
        lines += ["", "## The region's edge, objects too large, tall objects in the middle", "",
                  "Cut: objects the first (0.30 m) region holds only part of; the coordinator grows the region "
                  "and scans again. Too large: `bigNN` objects wider than the hand across both widths, which must be "
                  "left untouched with the reason \"too large\". Tall in the middle: `tallNN` cylinders the hand "
                  "arm has no lateral approach to, taken from above.", "",
                  "| ablation | family | looks again | cut | cut, removed | too large | too large, touched | \"too large\" reasons | "
                  "tall in the middle | tall, removed |", "|---|---|---|---|---|---|---|---|---|---|"]
        for (ab, fam), t in sorted(edge.items(), key=lambda kv: (list(ABLATIONS).index(kv[0][0]), kv[0][1])):
            if t[1] or t[3] or t[6]:
                lines.append(f"| {ab} | {fam} | " + " | ".join(str(v) for v in t) + " |")
    phys = {}
    for r in ok:
        t = phys.setdefault((r.ablation, r.family), [0] * 4)
        for k, v in enumerate((r.dropped, r.moved, r.toppled, r.fell_off)):
            t[k] += v
    if any(ab == "physical_world" for ab, _ in phys) or "world physical" in settings:
        lines += ["", "## Physical events (the simulator's truth)", "",
                  "Dropped: a held object that left the hand before it opened. Moved / toppled: an object other "
                  "than the held one that a hand motion displaced by more than 5 mm / tilted by more than 0.5 rad "
                  "(the object the hand let go of onto the table is among them, marked 'released' in the truth). "
                  "Fell off: an object that left the table without being released over the drop-off. "
                  "(Only the physical world logs them.)", "",
                  "| ablation | family | dropped | moved | toppled | fell off |", "|---|---|---|---|---|---|"]
        for (ab, fam), t in sorted(phys.items(), key=lambda kv: (list(ABLATIONS).index(kv[0][0]), kv[0][1])):
            lines.append(f"| {ab} | {fam} | " + " | ".join(str(v) for v in t) + " |")
        kinds = ("hand", "arm", "carried object")
        bins = (("peak < 1 N", 0.0, 1.0), ("1–5 N", 1.0, 5.0), ("≥ 5 N", 5.0, math.inf))
        struck = {}
        for r in ok:
            t = struck.setdefault((r.ablation, r.family), [0] * (len(kinds) + len(bins) + 1))
            for by, f in r.collision_detail:
                t[kinds.index(by)] += 1
                t[len(kinds) + (len(bins) if f is None else
                                next(i for i, (_, lo, hi) in enumerate(bins) if lo <= f < hi))] += 1
        if any(any(t) for t in struck.values()):
            lines += ["", "True collisions by what struck the object (the hand: fingers, palm, wrist; the arm's links; "
                      "the object the hand carried) and by the contact's peak force (not logged: a truth log "
                      "without forces):", "",
                      "| ablation | family | " + " | ".join(kinds) + " | " + " | ".join(b for b, _, _ in bins)
                      + " | not logged |", "|---|---|" + "---|" * (len(kinds) + len(bins) + 1)]
            for (ab, fam), t in sorted(struck.items(), key=lambda kv: (list(ABLATIONS).index(kv[0][0]), kv[0][1])):
                lines.append(f"| {ab} | {fam} | " + " | ".join(str(v) for v in t) + " |")
        lost = {}
        for r in ok:
            t = lost.setdefault((r.ablation, r.family), dict.fromkeys(LOST_EVENTS, 0))
            key = (r.ablation, r.family, r.seed)
            for k, v in lost_by_event(dirs[key], facts[key]).items():
                t[k] += v
        lines += ["", "Objects not removed, each under the first of these that happened to it: fell off the table, "
                  "dropped from the hand, toppled, pushed by a hand motion, boxed in by the objects left (as above), "
                  "or none of them (other: the coordinator's reason is under *objects left, by reason*).", "",
                  "| ablation | family | not removed | " + " | ".join(LOST_EVENTS) + " |",
                  "|---|---|---|" + "---|" * len(LOST_EVENTS)]
        for (ab, fam), t in sorted(lost.items(), key=lambda kv: (list(ABLATIONS).index(kv[0][0]), kv[0][1])):
            lines.append(f"| {ab} | {fam} | {sum(t.values())} | " + " | ".join(str(t[k]) for k in LOST_EVENTS) + " |")
    errors = [r for r in rounds if r.error]
    if errors:
        lines += ["", "## Rounds that did not finish", ""] + [f"- {r.ablation} {r.family} seed {r.seed}: {r.error}" for r in errors]
    figs = plots(rows, ok, out)
    lines += ["", "## Figures", ""] + [f"![{f.stem}]({f.name})" for f in figs]
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    (out / "rounds.json").write_text(json.dumps([asdict(r) for r in rounds], indent=1))
    return path


def plots(rows, rounds, out: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = []

    def save(fig, name):
        fig.tight_layout()
        figs.append(out / name)
        fig.savefig(figs[-1], dpi=110)
        plt.close(fig)

    labels = [f"{x['ablation']}\n{x['family']}" for x in rows]
    fig, ax = plt.subplots(figsize=(max(6, 0.9 * len(rows)) + 2, 4.2))
    xs = range(len(rows))
    for dx, key, label in ((-0.2, "gsr", "grasp success rate"), (0.2, "dr", "declutter rate")):
        vals = [100 * r[key] for r in rows]
        bars = ax.bar([x + dx for x in xs], [0 if math.isnan(v) else v for v in vals], 0.4, label=label)
        # The value on every bar ("–" where there was no attempt).
        ax.bar_label(bars, labels=["–" if math.isnan(v) else f"{v:.0f}" for v in vals], fontsize=7, padding=2)
    ax.set_xticks(list(xs), labels, rotation=60, ha="right", fontsize=7)
    ax.set_ylabel("%")
    ax.set_ylim(0, 112)
    # Outside the axes: it never covers a bar.
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    ax.set_title("Rates per family and ablation")
    save(fig, "rates.png")

    full = [r for r in rounds if r.ablation == "full"]
    if full:
        fig, ax = plt.subplots(figsize=(6, 3.5))
        med = [pct([r.stages.get(s, 0.0) for r in full], 0.5) for s in STAGES]
        p90 = [pct([r.stages.get(s, 0.0) for r in full], 0.9) for s in STAGES]
        bars = ax.bar(STAGES, med, label="median")
        ax.bar_label(bars, labels=[f"{v:.2g} s" for v in med], fontsize=7, padding=2)
        ax.scatter(STAGES, p90, color="k", marker="_", s=300, label="90th percentile")
        ax.set_yscale("log")
        ax.set_ylabel("seconds per round")
        ax.set_title("Time per stage (full system)")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
        save(fig, "stages.png")

        fig, ax = plt.subplots(figsize=(6, 3.5))
        for fam in FAMILIES:
            rs = [r for r in full if r.family == fam]
            if rs:
                ax.scatter([r.placed for r in rs], [r.wall for r in rs], label=fam)
        ax.set_xlabel("objects placed")
        ax.set_ylabel("round wall time (s)")
        ax.set_title("Time against the number of objects (full system)")
        ax.legend(title="family", loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
        save(fig, "time_vs_objects.png")
    return figs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--quick", action="store_true", help="1 scene per family and ablation (the default)")
    mode.add_argument("--full", action="store_true", help="100 scenes per family for the full system, 20 per ablation")
    ap.add_argument("-o", "--output", type=Path, default=None, help="report folder (default output/clutter-<time>)")
    ap.add_argument("--families", nargs="*", default=list(FAMILIES), choices=FAMILIES)
    ap.add_argument("--ablations", nargs="*", default=list(ABLATIONS), choices=list(ABLATIONS))
    ap.add_argument("--scenes", type=int, default=None, help="scenes per family (overrides the mode)")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--world", choices=list(WORLDS), default="physical",
                    help="the simulator's world for every round: physical (rigid-body physics, the default) or "
                         "geometric (scene_sim physics.enabled false: a grasp holds when every finger touches)")
    ap.add_argument("--time-scale", type=float, default=10.0,
                    help="simulated seconds per second (default 10: about what 2 cores carry of the camera's "
                         "stream without GUS losing frames)")
    ap.add_argument("--round-timeout", type=float, default=1200.0)
    ap.add_argument("--bin-dir", type=Path, default=REPO / "target" / "release")
    ap.add_argument("--domain-base", type=int, default=150)
    ap.add_argument("--resume", action="store_true",
                    help="keep the rounds already in the report folder (their round.json) and run the rest")
    ap.add_argument("--report-every", type=int, default=10,
                    help="rewrite the report every this many rounds (0 = at the end only)")
    args = ap.parse_args(argv)
    from tqdm import tqdm

    out = args.output or REPO / "output" / f"clutter-{time.strftime('%Y%m%d-%H%M%S')}"
    out.mkdir(parents=True, exist_ok=True)
    plan = []
    for ab in args.ablations:
        n = args.scenes if args.scenes is not None else (100 if ab == "full" else 20) if args.full else 1
        for fam in args.families:
            plan += [(ab, fam, args.first_seed + s) for s in range(n)]
    settings = (f"{len(plan)} rounds: {', '.join(args.ablations)} on {', '.join(args.families)}; "
                f"seeds from {args.first_seed}; world {args.world}; time scale {args.time_scale}; "
                f"`{' '.join(['retrieval-clutter-bench', *(argv if argv is not None else sys.argv[1:])])}`")
    rounds = []
    bar = tqdm(plan, unit="round", dynamic_ncols=True)
    for i, (ab, fam, seed) in enumerate(bar):
        bar.set_description(f"{ab} {fam} {seed}")
        kept = round_dir(out, ab, fam, seed) / "round.json"
        if args.resume and kept.is_file():
            saved = json.loads(kept.read_text())
            r = Round(**saved)
            if "collision_detail" not in saved and r.collisions:
                # A round kept from before the detail was recorded: from its truth log.
                try:
                    r.collision_detail = collision_detail(json.loads((kept.parent / "truth.json").read_text()))
                except (OSError, ValueError):
                    pass
        else:
            r = run_round(ab, fam, seed, out, args.time_scale, args.domain_base + i % 60, args.round_timeout,
                          args.bin_dir, args.world)
            kept.write_text(json.dumps(asdict(r), indent=1))
        rounds.append(r)
        if args.report_every and len(rounds) % args.report_every == 0 and len(rounds) < len(plan):
            report(rounds, out, settings + f" (interim: {len(rounds)} of {len(plan)} rounds)")
        done = [x for x in rounds if not x.error]
        att = sum(x.attempts for x in done)
        bar.set_postfix(GSR=f"{100 * sum(x.successes for x in done) / att:.0f}%" if att else "-",
                        DR=f"{100 * sum(x.removed for x in done) / max(1, sum(x.placed for x in done)):.0f}%",
                        coll=sum(x.collisions for x in done))
    path = report(rounds, out, settings)
    print(f"report: {path}")
    return 0 if all(not r.error for r in rounds) else 1


if __name__ == "__main__":
    sys.exit(main())
