"""The physical world checked by an independent engine: the canonical cases
of ``scene_sim::canonical`` (rapier, printed by the ``physics_cases``
binary) against the same cases in MuJoCo (``mujoco_cases.py``).

Each case must have its expected outcome in our engine. Where MuJoCo
agrees, the test says so; a case listed in ``KNOWN_DISAGREEMENTS`` must
still disagree (strict: when the engines come to agree, the entry must go),
and the report below says how. The comparison table is written to
``$RETRIEVAL_TEST_OUT`` (default: the pytest temporary folder) as
``physics_crosscheck.md``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import mujoco_cases  # noqa: E402  (needs PyPI mujoco: setup_ros_env.sh installs it)

BIN = Path(os.environ.get("RETRIEVAL_BIN_DIR", Path(__file__).resolve().parents[2] / "target" / "release"))

# Case -> how the engines disagree (measured with this test's table).
KNOWN_DISAGREEMENTS = {
    "can_cylindrical_transport": (
        "At the coupled fingers' inner edges MuJoCo's box-cylinder contact takes its normal sideways "
        "(along the finger's width, where the finger is rigid, not along its closing slide), so the two "
        "fingers slide 5 mm into the can's curved side while pinching it sideways with 42 N each, and the "
        "can stays on the table while the hand rises (a convex mesh for the can, or stiffer contacts, keep "
        "the outcome). Ours holds it through the lift and the carry."
    ),
}


def test_canonical_cases_in_rapier_and_mujoco(tmp_path):
    ours = json.loads(subprocess.run([str(BIN / "physics_cases")], check=True, capture_output=True,
                                     text=True, timeout=120).stdout)
    theirs = {c["name"]: c for c in mujoco_cases.run_all()}
    lines = ["| case | expected | ours (rapier) | MuJoCo | agree |", "|---|---|---|---|---|"]
    problems = []
    for c in ours:
        m = theirs[c["name"]]
        agree = c["outcome"] == m["outcome"]
        lines.append(f"| {c['name']} | {c['expect']} | {c['outcome']} ({c['value']:.4g}) "
                     f"| {m['outcome']} ({m['value']:.4g}) | {'yes' if agree else 'no: ' + KNOWN_DISAGREEMENTS.get(c['name'], '?')} |")
        if not c["outcome"]:
            problems.append(f"{c['name']}: our engine does not do what it must ({c['measure']} = {c['value']})")
        if c["name"] in KNOWN_DISAGREEMENTS:
            if agree:
                problems.append(f"{c['name']}: the engines now agree; drop it from KNOWN_DISAGREEMENTS")
        elif not agree:
            problems.append(f"{c['name']}: MuJoCo disagrees ({m['value']:.4g} against our {c['value']:.4g}, "
                            f"{c['measure']})")
    out = Path(os.environ.get("RETRIEVAL_TEST_OUT", tmp_path))
    out.mkdir(parents=True, exist_ok=True)
    (out / "physics_crosscheck.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    assert not problems, "\n".join(problems)
