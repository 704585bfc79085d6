"""Build the report's dog with tiphys.ModelBuilder: rounded parts (capsules and ellipsoids, each a
closed surface), the report's joint table, a position servo on every joint, named postures.

Standing with every joint at 0: legs vertical, x forward, y left, z up, the torso joint (between
front and rear torso) at ``leg_root_height + 0.03`` above the ground.
"""

from __future__ import annotations

import functools
import warnings

import numpy as np

import tiphys

from .spec import AXES, DENSITY, JOINT_TABLE, TOTAL_MASS, DogShape

FUR = (0.78, 0.55, 0.32, 1.0)
DARK = (0.35, 0.22, 0.14, 1.0)


@functools.cache
def torso_scale(s: DogShape) -> float:
    """Factor on both torso radii that gives the dog the report's mass at the report's density
    (cached per shape: the bisection builds the dog 50 times)."""
    lo, hi = 0.2, 3.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _build(s, mid).total_mass < TOTAL_MASS else (lo, mid)
    return 0.5 * (lo + hi)


def _axis_joints(b, body, part, name, servo, joints, acts):
    kp, kv, tmax = servo
    for ax, (lo, hi) in JOINT_TABLE[part].items():
        jn = f"{name}_{ax}"
        j = b.add_hinge(body, axis=AXES[ax], range=np.deg2rad([lo, hi]), damping=0.02, armature=0.002, name=jn)
        joints.append(jn)
        acts.append(b.add_position_actuator(j, kp=kp, kv=kv, forcerange=(-tmax, tmax),
                                            ctrlrange=np.deg2rad([lo, hi]), name=jn))


def build_dog(shape: DogShape | None = None, timestep: float = 0.002, ground: bool = True,
              self_collision: bool = True, friction: float = 1.0):
    """Return the dog as a ``tiphys.Model`` with keyframes for the named postures."""
    s = shape or DogShape()
    with warnings.catch_warnings():
        # the ellipsoid head does not collide with the legs (tiphys has no capsule-ellipsoid pair)
        warnings.filterwarnings("ignore", message=".*capsule-ellipsoid.*")
        model = _build(s, torso_scale(s), timestep, ground, self_collision, friction)
    return _with_postures(model)


def _build(s: DogShape, k: float, timestep: float = 0.002, ground: bool = True, self_collision: bool = True,
           friction: float = 1.0):
    rf, rr = k * s.front_torso_r, k * s.rear_torso_r
    ht = s.leg_root_height + 0.03
    b = tiphys.ModelBuilder(timestep=timestep, source="<dog>")
    if ground:
        b.add_ground(friction=friction)
    joints, acts = [], []
    cap = dict(density=DENSITY, friction=friction, rgba=FUR)
    front = b.add_body(0, pos=(0, 0, ht), name="torso_front")
    b.add_free_joint(front, name="root")
    b.add_geom(front, "capsule", size=(rf, s.front_torso_len / 2), pos=(0.05 + s.front_torso_len / 2, 0, 0),
               quat=_along_x(), name="torso_front", **cap)
    rear = b.add_body(front, pos=(0, 0, 0), name="torso_rear")
    _axis_joints(b, rear, "torso", "torso", s.servo_torso, joints, acts)
    b.add_geom(rear, "capsule", size=(rr, s.rear_torso_len / 2), pos=(-0.045 - s.rear_torso_len / 2, 0, 0),
               quat=_along_x(), name="torso_rear", **cap)
    def add_leg(leg):
        fore = leg.endswith("f")
        side = 1.0 if leg.startswith("l") else -1.0
        parent = front if fore else rear
        x = s.shoulder_x if fore else s.hip_x
        up = b.add_body(parent, pos=(x, side * s.leg_y, -0.03), name=f"{leg}_upper")
        _axis_joints(b, up, "leg_root", f"{leg}_root", s.servo_leg, joints, acts)
        b.add_geom(up, "capsule", size=(s.upper_r, s.upper_len / 2), pos=(0, 0, -s.upper_len / 2),
                   name=f"{leg}_upper", **cap)
        lo = b.add_body(up, pos=(0, 0, -s.upper_len), name=f"{leg}_lower")
        _axis_joints(b, lo, "front_upper" if fore else "hind_upper", f"{leg}_upper", s.servo_leg, joints, acts)
        b.add_geom(lo, "capsule", size=(s.lower_r, s.lower_len / 2), pos=(0, 0, -s.lower_len / 2),
                   name=f"{leg}_lower", **cap)
        paw = b.add_body(lo, pos=(0, 0, -s.lower_len), name=f"{leg}_paw")
        _axis_joints(b, paw, "front_lower" if fore else "hind_lower", f"{leg}_lower", s.servo_leg, joints, acts)
        b.add_geom(paw, "capsule", size=(s.paw_r, np.hypot(0.02, s.paw_len) / 2), pos=(0.01, 0, -s.paw_len / 2),
                   quat=tiphys.rotations.zaxis_quat((0.02, 0, -s.paw_len)), name=f"{leg}_paw",
                   **dict(cap, rgba=DARK))

    # bodies are added depth first (MuJoCo's order): rear torso and hind legs, neck and head, fore legs
    add_leg("lh")
    add_leg("rh")
    neck = b.add_body(front, pos=(0.05 + s.front_torso_len, 0, 0.04), name="neck")
    _axis_joints(b, neck, "neck", "neck", s.servo_neck, joints, acts)
    b.add_geom(neck, "capsule", size=(s.neck_r, np.hypot(0.05, 0.06) / 2), pos=(0.025, 0, 0.03),
               quat=tiphys.rotations.zaxis_quat((0.05, 0, 0.06)), name="neck", **cap)
    head_z = 0.365 - s.head[2] - ht - 0.04
    head = b.add_body(neck, pos=(0.055, 0, head_z), name="head")
    b.add_geom(head, "ellipsoid", size=s.head, name="head", **cap)
    b.add_geom(head, "capsule", size=(s.snout_r, np.hypot(0.03, 0.005) / 2), pos=(0.045, 0, -0.0125),
               quat=tiphys.rotations.zaxis_quat((0.03, 0, -0.005)), name="snout", **dict(cap, rgba=DARK))
    add_leg("lf")
    add_leg("rf")
    return b.finalize(self_collision=self_collision)


def _along_x():
    return tiphys.rotations.zaxis_quat((1.0, 0, 0))


def _with_postures(model):
    from .postures import keyframes

    keys = keyframes(model)
    return type(model)(**{**{f: getattr(model, f) for f in model.__dataclass_fields__}, "keyframes": keys})
