"""The clutter benchmark's scene generator (seeded, non-overlapping, the
families' properties) and one round of the benchmark end to end through the
node graph, with its report."""
import json
import math
import os
import subprocess
import sys

import pytest

from conftest import REPO

pytestmark = pytest.mark.timeout(600)


def test_boxed_in_means_no_pair_of_opposite_sides_a_finger_reaches():
    from retrieval_tools.clutter import boxed_in

    def box(x, y, a=0.02, b=0.02):
        return {"shape": "box", "x": x, "y": y, "yaw": 0.0, "size": [a, b, 0.03]}

    target = box(0.0, 0.0)
    # Touching on +x and on +y: each axis is blocked on one side.
    assert boxed_in(target, [box(0.0405, 0.0), box(0.0, 0.0405)])
    # Touching on both x sides only: the fingers close along y.
    assert not boxed_in(target, [box(0.0405, 0.0), box(-0.0405, 0.0)])
    # A 25 mm gap on +y takes a 15 mm finger opened 4 mm off the side.
    assert not boxed_in(target, [box(0.0405, 0.0), box(0.0, 0.065)])
    # A 15 mm gap does not.
    assert boxed_in(target, [box(0.0405, 0.0), box(0.0, 0.055)])
    # A round neighbour's empty corner is no obstacle.
    round_one = {"shape": "cylinder", "x": 0.048, "y": 0.048, "yaw": 0.0, "size": [0.03, 0.03, 0.03]}
    assert not boxed_in(target, [round_one])
    # 30 mm boxes 8 mm off all four sides: no axis is free for a box, but a
    # round one is closed on between them, turned 45 degrees (as the planner does).
    d = 0.02 + 0.008 + 0.015
    around = [box(x, y, 0.015, 0.015) for x, y in ((d, 0.0), (0.0, d), (-d, 0.0), (0.0, -d))]
    assert boxed_in(target, around)
    can = {"shape": "cylinder", "x": 0.0, "y": 0.0, "yaw": 0.0, "size": [0.02, 0.02, 0.03]}
    assert not boxed_in(can, around)
    # Crates touching its +x and +y sides with their ends (scene boxed_in):
    # the diagonal between their ends is free for the can, not for the block.
    crates = [box(0.0905, -0.065, 0.07, 0.07), box(-0.065, 0.0905, 0.07, 0.07)]
    assert not boxed_in(can, crates)
    assert boxed_in(target, crates)
    # Closer all round, no turn passes.
    d = 0.02 + 0.002 + 0.015
    assert boxed_in(can, [box(x, y, 0.015, 0.015) for x, y in ((d, 0.0), (0.0, d), (-d, 0.0), (0.0, -d))])


def test_objects_not_removed_are_put_down_to_the_first_physical_event_that_explains_them(tmp_path):
    import yaml

    from retrieval_tools.clutter import lost_by_event

    def box(name, x, y):
        return {"name": name, "shape": "box", "x": x, "y": y, "yaw": 0.0, "size": [0.02, 0.02, 0.03]}

    # o1 removed; o2 fell off after being pushed; o3 dropped; o4 pushed and still there; o5, o6 and o7
    # still there, o5 boxed in by o6 (on +x) and o7 (on +y); o6 and o7 are not.
    objects = [box("o1", -0.2, -0.2), box("o2", 0.2, -0.2), box("o3", -0.2, 0.2), box("o4", 0.2, 0.2),
               box("o5", 0.0, 0.0), box("o6", 0.0405, 0.0), box("o7", 0.0, 0.0405)]
    (tmp_path / "scene.yaml").write_text(yaml.safe_dump({"objects": objects}))
    truth = {"objects": [{"name": n} for n in ("o4", "o5", "o6", "o7")], "removed": [1],
             "fell_off": [{"object": 2, "during": "move"}], "moved": [{"object": 2, "during": "move"},
                                                                    {"object": 4, "during": "move"}],
             "dropped": [{"object": 3, "during": "move"}], "toppled": []}
    (tmp_path / "truth.json").write_text(json.dumps(truth))
    assert lost_by_event(tmp_path) == {"fell off": 1, "dropped": 1, "pushed": 1, "boxed in": 1, "other": 2}
    assert lost_by_event(tmp_path / "missing") == {}


def test_a_rounds_world_is_its_own_unless_the_ablation_names_one():
    from retrieval_tools.clutter import round_params

    # The geometric world moves nothing a push sweeps against: no pushes there.
    assert round_params("geometric", "full") == ["scene_sim:physics.enabled:=false",
                                                 "retrieval_planner:push.enabled:=false"]
    assert round_params("physical", "no_lateral") == ["scene_sim:physics.enabled:=true",
                                                      "retrieval_planner:lateral_approaches:=false"]
    assert round_params("physical", "no_pushes") == ["scene_sim:physics.enabled:=true",
                                                     "retrieval_planner:push.enabled:=false"]
    # The physical_world ablation is the physical world, with its pushes, whatever the run's world.
    assert round_params("geometric", "physical_world") == ["scene_sim:physics.enabled:=true",
                                                           "retrieval_planner:push.enabled:=true"]


def test_generated_scenes_are_seeded_and_follow_their_family():
    from retrieval_tools.scenes import FAMILIES, HALF_REGION, HALF_SQUARE, HALF_TABLE, _corners, _overlap, cut_by_region, generate

    assert generate("packed", 7) == generate("packed", 7)
    assert generate("packed", 7) != generate("packed", 8)
    with pytest.raises(ValueError):
        generate("pile", 0)
    contacts = 0
    for fam in FAMILIES:
        for seed in range(30):
            objs = generate(fam, seed)["objects"]
            lo, hi = {"isolated": (4, 5), "packed": (5, 12), "tall": (5, 8), "spread": (5, 8), "oversized": (4, 7),
                      "tall_middle": (4, 8)}[fam]
            assert lo <= len(objs) <= hi, (fam, seed, len(objs))
            assert len({o["name"] for o in objs}) == len(objs)
            region = {"x": 0.0, "y": 0.0, "yaw": 0.0, "size": [HALF_REGION, HALF_REGION]}
            half = HALF_SQUARE if fam in ("isolated", "packed", "tall") else HALF_TABLE
            for i, a in enumerate(objs):
                assert all(abs(x) <= half + 1e-9 and abs(y) <= half + 1e-9 for x, y in _corners(a))
                # Every object reaches into the first region.
                assert _overlap(a, region), (fam, seed, a)
                if a["name"].startswith("big"):
                    # Too large for the PENN hand (13 cm aperture) across either width.
                    assert 2 * min(a["size"][0], a["size"][1]) > 0.14, a
                else:
                    # Every other object fits the hand across its smaller width.
                    assert 2 * min(a["size"][0], a["size"][1]) < 0.11
                if a["name"].startswith("tall"):
                    assert math.hypot(a["x"], a["y"]) <= 0.06 and 2 * a["size"][2] >= 0.15, a
                for b in objs[i + 1:]:
                    assert not _overlap(a, b, -1e-4), (fam, seed, a, b)
                    if fam == "isolated":
                        assert math.hypot(a["x"] - b["x"], a["y"] - b["y"]) >= 0.085
                    if fam == "packed" and _overlap(a, b, 0.002):
                        contacts += 1
            if fam == "tall":
                tall = [o for o in objs if o["size"][2] > 0.06 and o["size"][2] / max(o["size"][:2]) > 2]
                assert len(tall) >= 0.3 * len(objs), (seed, objs)
            if fam == "spread":
                assert sum(cut_by_region(o) for o in objs) >= 2, (seed, objs)
            if fam == "oversized":
                assert [o["name"] for o in objs].count("big01") == 1
            if fam == "tall_middle":
                assert 1 <= sum(o["name"].startswith("tall") for o in objs) <= 2
    assert contacts >= 30, "packed scenes hold objects in contact"


def test_one_benchmark_round_through_the_node_graph_writes_the_report(tmp_path, domain_id):
    out = tmp_path / "bench"
    env = dict(os.environ)
    r = subprocess.run([sys.executable, "-m", "retrieval_tools.clutter", "--world", "geometric", "--families",
                        "isolated", "--ablations", "full", "--scenes", "1", "-o", str(out), "--domain-base", str(domain_id),
                        "--bin-dir", os.environ.get("RETRIEVAL_BIN_DIR", str(REPO / "target" / "release"))],
                       env=env, capture_output=True, text=True, timeout=540)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    (rnd,) = json.loads((out / "rounds.json").read_text())
    assert rnd["error"] == ""
    # The isolated scene of seed 0 is cleared without a collision.
    assert rnd["placed"] >= 4 and rnd["removed"] == rnd["placed"], rnd
    assert rnd["attempts"] >= rnd["placed"] and rnd["successes"] == rnd["removed"]
    assert rnd["collisions"] == 0
    assert all(rnd["stages"][s] > 0 for s in ("scanning", "gus", "segmentation", "fitting", "planning", "motion"))
    text = (out / "report.md").read_text()
    assert "| full | isolated | 1 |" in text and "100.0 %" in text
    for png in ("rates.png", "stages.png", "time_vs_objects.png"):
        assert (out / png).stat().st_size > 5000


def test_one_round_in_the_physical_world_clears_the_isolated_scene(tmp_path, domain_id):
    """`--world physical` (the default): the same round with rigid-body physics. Isolated seed 0 holds a rounded
    block (a cylindrical grasp once squeezed it out of the hand: its body had the mass of its inner
    box) and boxes (a fingertip once landed on a corner under a spherical grasp, which boxes no longer get)."""
    out = tmp_path / "bench"
    r = subprocess.run([sys.executable, "-m", "retrieval_tools.clutter", "--world", "physical", "--families",
                        "isolated", "--ablations", "full", "--scenes", "1", "-o", str(out), "--domain-base",
                        str(domain_id), "--bin-dir",
                        os.environ.get("RETRIEVAL_BIN_DIR", str(REPO / "target" / "release"))],
                       env=dict(os.environ), capture_output=True, text=True, timeout=540)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-3000:]
    (rnd,) = json.loads((out / "rounds.json").read_text())
    assert rnd["error"] == ""
    assert rnd["placed"] >= 4 and rnd["removed"] == rnd["placed"], rnd
    assert rnd["successes"] == rnd["removed"] and rnd["collisions"] == 0, rnd
    assert rnd["dropped"] == 0 and rnd["fell_off"] == 0, rnd
    text = (out / "report.md").read_text()
    assert "world physical" in text and "## Physical events" in text
    # The simulator ran the physical world (only it lets the scene settle under gravity).
    assert "settled under gravity" in next((out / "rounds").rglob("scene_sim.log")).read_text()
