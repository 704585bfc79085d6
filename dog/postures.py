"""Named postures of the dog, all within the joint table: joint angles (degrees) by joint name,
a root orientation, and a root height that puts the lowest point of the dog on the ground."""

from __future__ import annotations

import numpy as np

from tiphys.fk import model_extent
from tiphys.rotations import axis_angle_quat, quat_mul

from .spec import LEGS

# joint name -> degrees (absent joints: 0). "z" joints: positive swings forward (see spec.AXES).
POSTURES = {
    "stand": ({}, (1.0, 0.0, 0.0, 0.0)),
    # on its right side (right side down: roll +90 degrees about x), legs relaxed and slightly bent
    "lie-right": ({**{f"{l}_upper_z": 25 if l.endswith("f") else -25 for l in LEGS},
                   **{f"{l}_lower_z": -35 if l.endswith("f") else 35 for l in LEGS},
                   "neck_z": 10}, tuple(axis_angle_quat((1, 0, 0), np.pi / 2))),
    # half-way up from lie-right (rolled 45 degrees onto its right side, legs as standing): a
    # curriculum start for stand-up (evolution/tasks.py)
    "lean-right": ({}, tuple(axis_angle_quat((1, 0, 0), np.pi / 4))),
    # what the stand-up the recipe continues (behaviours/starts/stand-up-continued) stands in: crouched,
    # the spine twisted (torso joints at 34-44 degrees)
    # and the torso leaning 24 degrees to the right and 19 nose-up: the medians over its last 2 s on 32
    # drawn starts (docs/results.md). Its rocking gait holds it there; still targets let it roll over.
    # The start of the balance task (evolution/tasks.py)
    "crouch": ({"torso_x": 43, "torso_y": 44, "torso_z": -34, "neck_x": -4, "neck_y": -49, "neck_z": -30,
                "lf_root_x": 29, "lf_root_z": 53, "lf_upper_z": 22, "lf_lower_z": -3,
                "rf_root_x": 30, "rf_root_z": -56, "rf_upper_z": 6, "rf_lower_z": -3,
                "lh_root_x": -30, "lh_root_z": -53, "lh_upper_z": -21, "lh_lower_z": 6,
                "rh_root_x": -22, "rh_root_z": 53, "rh_upper_z": -5, "rh_lower_z": 2},
               tuple(quat_mul(axis_angle_quat((1, 0, 0), np.deg2rad(24.2)),
                              axis_angle_quat((0, 1, 0), np.deg2rad(19.2))))),
    # "fuse": lying down on its belly, fore legs folded under, hind legs tucked
    "prone": ({**{f"{l}_root_z": 55 for l in ("lf", "rf")}, **{f"{l}_upper_z": -30 for l in ("lf", "rf")},
               **{f"{l}_lower_z": -110 for l in ("lf", "rf")},
               **{f"{l}_root_z": 60 for l in ("lh", "rh")}, **{f"{l}_upper_z": -100 for l in ("lh", "rh")},
               **{f"{l}_lower_z": 100 for l in ("lh", "rh")}, "neck_z": 20}, (1.0, 0.0, 0.0, 0.0)),
    # "kaikyaku": legs spread, fore legs forward and out, hind legs back and out, belly down
    "splits": ({"lf_root_z": 60, "rf_root_z": 60, "lh_root_z": -60, "rh_root_z": -60,
                "lf_root_x": 30, "rf_root_x": -30, "lh_root_x": 30, "rh_root_x": -30,
                "lf_upper_z": 30, "rf_upper_z": 30, "lh_upper_z": -30, "rh_upper_z": -30}, (1.0, 0.0, 0.0, 0.0)),
}


def posture_qpos(model, name: str, clearance: float = 0.0005) -> np.ndarray:
    """qpos of posture ``name``: the root at x = y = 0, lowered until the dog touches the ground."""
    angles, quat = POSTURES[name]
    q = np.array(model.qpos0, float)
    for jn, deg in angles.items():
        j = model.joint(jn)
        lo, hi = np.rad2deg(model.jnt_range[j])
        if not lo - 1e-9 <= deg <= hi + 1e-9:
            raise ValueError(f"posture {name}: {jn} = {deg} deg is outside its range [{lo:.0f}, {hi:.0f}]")
        q[model.jnt_qposadr[j]] = np.deg2rad(deg)
    q[0:3] = (0.0, 0.0, 1.0)
    q[3:7] = quat_mul(np.asarray(quat, float), [1.0, 0, 0, 0])
    q[2] = 1.0 + model_extent(model, q, (0, 0, -1.0)) + clearance  # extent along -z is minus the lowest z
    return q


def keyframes(model) -> dict:
    """Every posture as a keyframe: qpos, zero qvel, and servo targets that hold it (ctrl)."""
    out = {}
    for name in POSTURES:
        q = posture_qpos(model, name)
        ctrl = np.array([q[model.jnt_qposadr[model.act_jnt[u]]] for u in range(model.nu)])
        out[name] = {"qpos": q, "qvel": np.zeros(model.nv), "ctrl": ctrl}
    return out
