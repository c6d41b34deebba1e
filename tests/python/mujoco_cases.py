"""The canonical physical cases of ``scene_sim::canonical`` in MuJoCo, an
engine independent of ours (rapier), from the same geometry, masses,
frictions and hand script.

    .venv-ros/bin/python tests/python/mujoco_cases.py     # prints the JSON list

The hand is a mocap palm pointing down (fingers hanging below it) with
each finger a box on a slide joint along its closing direction: a stiff
position servo (40 N at most) holds it open, and closing switches it to a
constant force (the grip: 5 N per finger, the thumb with the others' sum),
as our motor does. A contact's friction is the object's (the geom priority
makes MuJoCo take it, as our pads' min rule does)."""

from __future__ import annotations

import json
import math

import numpy as np

import mujoco

PALM_TO_WRIST, FINGER_L, FINGER_T, FINGER_W = 0.10, 0.09, 0.015, 0.02
SPACING = 0.04
DT = 0.002


def _box(name, half, pos, yaw=0.0, density=700.0, friction=0.5):
    q = f"{math.cos(yaw / 2)} 0 0 {math.sin(yaw / 2)}"
    return (f'<body name="{name}" pos="{pos[0]} {pos[1]} {pos[2]}" quat="{q}"><freejoint/>'
            f'<geom type="box" size="{half[0]} {half[1]} {half[2]}" density="{density}" '
            f'friction="{friction} 0.005 0.0001" priority="1"/></body>')


def _cyl(name, r, half_h, pos, density=700.0, friction=0.5):
    return (f'<body name="{name}" pos="{pos[0]} {pos[1]} {pos[2]}"><freejoint/>'
            f'<geom type="cylinder" size="{r} {half_h}" density="{density}" '
            f'friction="{friction} 0.005 0.0001" priority="1"/></body>')


def _hand(layout: str, aperture: float, palm):
    """Fingers as (name, side y sign, x offset); the thumb first."""
    if layout == "pinch":
        fingers = [("thumb", 1.0, 0.0), ("f1", -1.0, 0.0)]
    else:
        fingers = [("thumb", 1.0, 0.0), ("f1", -1.0, -SPACING / 2), ("f2", -1.0, SPACING / 2)]
    r = aperture / 2
    parts = [f'<body name="palm" mocap="true" pos="{palm[0]} {palm[1]} {palm[2]}">'
             f'<geom type="cylinder" size="0.045 0.01" pos="0 0 0.01" contype="2" conaffinity="1"/>']
    acts = []
    for name, side, x in fingers:
        # The finger's centre at r + t/2 from the axis; the slide coordinate q
        # is the inner face's distance from the axis minus r.
        parts.append(
            f'<body name="{name}" pos="{x} {side * (r + FINGER_T / 2)} {-FINGER_L / 2}">'
            f'<joint name="{name}_slide" type="slide" axis="0 {side} 0" range="{-r} {0.065 - r}" damping="2"/>'
            f'<geom type="box" size="{FINGER_W / 2} {FINGER_T / 2} {FINGER_L / 2}" mass="0.05" '
            f'friction="1.0 0.005 0.0001" contype="2" conaffinity="1"/></body>')
        acts.append(f'<position name="{name}_hold" joint="{name}_slide" kp="4000" kv="100" forcerange="-40 40" forcelimited="true"/>')
        acts.append(f'<motor name="{name}_squeeze" joint="{name}_slide" gear="1"/>')
    parts.append("</body>")
    return "".join(parts), "".join(acts), [f[0] for f in fingers]


def _model(objects: str, layout: str, aperture: float, palm):
    hand, acts, fingers = _hand(layout, aperture, palm)
    xml = f"""<mujoco>
  <option timestep="{DT}" gravity="0 0 -9.81" cone="elliptic" impratio="10"><flag multiccd="enable"/></option>
  <default><geom solref="0.01 1" solimp="0.9 0.95 0.001"/></default>
  <worldbody>
    <geom name="table" type="box" size="0.3 0.3 0.05" pos="0 0 -0.05" friction="0.5 0.005 0.0001" contype="1" conaffinity="3"/>
    {objects}
    {hand}
  </worldbody>
  <actuator>{acts}</actuator>
</mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    return m, d, fingers


class Case:
    def __init__(self, objects, layout, aperture, wrist):
        self.wrist = np.array(wrist, dtype=float)
        self.m, self.d, self.fingers = _model(objects, layout, aperture, self._palm(self.wrist))
        mujoco.mj_forward(self.m, self.d)

    @staticmethod
    def _palm(wrist):
        return (wrist[0], wrist[1], wrist[2] - PALM_TO_WRIST)

    def body_pos(self, name):
        return self.d.body(name).xpos.copy()

    def tilt(self, name):
        r = self.d.body(name).xmat.reshape(3, 3)
        return math.acos(max(-1.0, min(1.0, r[2, 2])))

    def step_to(self, wrist, seconds):
        """The palm moved linearly to ``wrist`` over ``seconds``."""
        start = self.wrist.copy()
        n = max(1, round(seconds / DT))
        for k in range(1, n + 1):
            w = start + (np.array(wrist) - start) * k / n
            self.d.mocap_pos[0] = self._palm(w)
            mujoco.mj_step(self.m, self.d)
        self.wrist = np.array(wrist, dtype=float)

    def settle(self, seconds):
        self.step_to(self.wrist, seconds)

    def close(self, grip):
        others = len(self.fingers) - 1
        for i, name in enumerate(self.fingers):
            hold = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{name}_hold")
            self.m.actuator_gainprm[hold, 0] = 0.0
            self.m.actuator_biasprm[hold, 1] = 0.0
            self.m.actuator_biasprm[hold, 2] = 0.0
            squeeze = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{name}_squeeze")
            # Towards the axis: the slide's negative direction.
            self.d.ctrl[squeeze] = -grip * (others if i == 0 else 1)
        self.settle(1.0)

    def contact_force(self, body):
        """Largest normal force between a hand geom and the body's geoms now, newtons."""
        bid = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_BODY, body)
        hand = {mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_BODY, n) for n in ["palm", *self.fingers]}
        best = 0.0
        f = np.zeros(6)
        for i in range(self.d.ncon):
            c = self.d.contact[i]
            b1, b2 = self.m.geom_bodyid[c.geom1], self.m.geom_bodyid[c.geom2]
            if (b1 == bid and b2 in hand) or (b2 == bid and b1 in hand):
                mujoco.mj_contactForce(self.m, self.d, i, f)
                best = max(best, abs(f[0]))
        return best


def trapezoid(length, v, a, steps):
    """Durations of equal steps under a trapezoidal profile (as ours)."""
    total = length
    vp = min(v, math.sqrt(a * total))
    d_acc = vp * vp / (2 * a)

    def t_of(s):
        if s <= d_acc:
            return math.sqrt(2 * s / a)
        if s <= total - d_acc:
            return vp / a + (s - d_acc) / vp
        cruise = max(0.0, total - 2 * d_acc) / vp
        return 2 * vp / a + cruise - math.sqrt(2 * max(0.0, total - s) / a)

    out, prev = [], 0.0
    for k in range(1, steps + 1):
        t = t_of(min(total, length * k / steps))
        out.append(max(0.0, t - prev))
        prev = t
    return out


def box_at_rest():
    c = Case(_box("b", (0.03, 0.02, 0.04), (0.05, 0.02, 0.04), yaw=0.3), "cylindrical", 0.13, (0.0, -0.25, 0.6))
    c.settle(0.2)
    before = c.body_pos("b")
    c.settle(10.0)
    return float(np.linalg.norm(c.body_pos("b") - before))


def can_cylindrical_transport():
    c = Case(_cyl("can", 0.03, 0.06, (0, 0, 0.06)), "cylindrical", 0.10, (0, 0, 0.35))
    c.step_to((0, 0, 0.235), 1.4)
    c.close(5.0)
    for target, length in [((0, 0, 0.435), 0.2), ((0.4, 0, 0.435), 0.4)]:
        start = c.wrist.copy()
        for k, dt in enumerate(trapezoid(length, 0.2, 1.0, 50)):
            c.step_to(start + (np.array(target) - start) * (k + 1) / 50, dt)
    return float(c.body_pos("can")[2])


def brick_pinch_slips():
    c = Case(_box("brick", (0.02, 0.02, 0.05), (0, 0, 0.05), density=2500, friction=0.1), "pinch", 0.08, (0, 0, 0.4))
    c.step_to((0, 0, 0.25), 1.0)
    c.close(5.0)
    z0 = c.body_pos("brick")[2]
    c.step_to((0, 0, 0.40), 1.5)
    return float(c.body_pos("brick")[2] - z0)


def rod_push_topples():
    c = Case(_cyl("rod", 0.012, 0.09, (0, 0, 0.09)), "pinch", 0.0, (-0.08, 0, 0.31))
    c.settle(0.3)
    c.step_to((0.12, 0, 0.31), 2.0)
    c.settle(2.0)
    return c.tilt("rod")


def edge_landing_moves_neighbour():
    objects = _box("target", (0.02, 0.02, 0.04), (0, 0, 0.04)) + _box("next", (0.02, 0.02, 0.03), (0, 0.075, 0.03))
    c = Case(objects, "pinch", 0.10, (0, 0, 0.4))
    before = c.body_pos("next")
    c.step_to((0, 0, 0.2), 2.0)
    c.settle(1.0)
    after = c.body_pos("next")
    return float(max(np.linalg.norm(after - before), c.tilt("next") * 0.03))


# name -> (run, outcome from the value), the thresholds of scene_sim::canonical.
CASES = {
    "box_at_rest": (box_at_rest, lambda v: v < 1e-4),
    "can_cylindrical_transport": (can_cylindrical_transport, lambda v: v > 0.2),
    "brick_pinch_slips": (brick_pinch_slips, lambda v: v < 0.02),
    "rod_push_topples": (rod_push_topples, lambda v: v > 1.0),
    "edge_landing_moves_neighbour": (edge_landing_moves_neighbour, lambda v: v > 0.002),
}


def run_all():
    out = []
    for name, (run, ok) in CASES.items():
        v = run()
        out.append({"name": name, "outcome": bool(ok(v)), "value": v})
    return out


if __name__ == "__main__":
    print(json.dumps(run_all(), indent=1))
