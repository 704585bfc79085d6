"""What a model's finalize derives from its parts: body mass properties from the geoms, and the
table of candidate contact pairs (which geoms may touch, with their kernel's pair kind).
"""

from __future__ import annotations

import warnings

import numpy as np

from .layout import (
    GEOM_BOX,
    GEOM_CAPSULE,
    GEOM_CYLINDER,
    GEOM_ELLIPSOID,
    GEOM_MESH,
    GEOM_NAMES,
    GEOM_PLANE,
    GEOM_SPHERE,
    PAIR_BOX_BOX,
    PAIR_BOX_CAPSULE,
    PAIR_BOX_SPHERE,
    PAIR_CAPSULE_CAPSULE,
    PAIR_PLANE_BOX,
    PAIR_PLANE_CAPSULE,
    PAIR_PLANE_CYLINDER,
    PAIR_PLANE_ELLIPSOID,
    PAIR_PLANE_MESH,
    PAIR_PLANE_SPHERE,
    PAIR_SLOTS,
    PAIR_SPHERE_CAPSULE,
    PAIR_SPHERE_SPHERE,
)
from .rotations import quat_to_mat


class ModelError(ValueError):
    """A model description that cannot be compiled; ``line``: where in its source file, if known."""

    def __init__(self, msg: str, line: int | None = None):
        super().__init__(msg)
        self.line = line

_PLANE_PAIR = {GEOM_SPHERE: PAIR_PLANE_SPHERE, GEOM_CAPSULE: PAIR_PLANE_CAPSULE,
               GEOM_ELLIPSOID: PAIR_PLANE_ELLIPSOID, GEOM_CYLINDER: PAIR_PLANE_CYLINDER,
               GEOM_BOX: PAIR_PLANE_BOX, GEOM_MESH: PAIR_PLANE_MESH}
# (type a, type b) with a <= b in this order -> pair kind, and whether the kernel wants them swapped
_GEOM_PAIR = {(GEOM_SPHERE, GEOM_SPHERE): (PAIR_SPHERE_SPHERE, False),
              (GEOM_SPHERE, GEOM_CAPSULE): (PAIR_SPHERE_CAPSULE, False),
              (GEOM_CAPSULE, GEOM_CAPSULE): (PAIR_CAPSULE_CAPSULE, False),
              (GEOM_SPHERE, GEOM_BOX): (PAIR_BOX_SPHERE, True),
              (GEOM_CAPSULE, GEOM_BOX): (PAIR_BOX_CAPSULE, True),
              (GEOM_BOX, GEOM_BOX): (PAIR_BOX_BOX, False)}


def mass_properties(bodies, geoms) -> tuple:
    """(mass (nb,), centre of mass (nb, 3), inertia about it (nb, 3, 3)) per body in its frame: the
    body's own where given, else summed over its geoms (their mass, or density times volume)."""
    nb = len(bodies)
    mass = np.zeros(nb)
    ipos = np.zeros((nb, 3))
    inertia = np.zeros((nb, 3, 3))
    for bi in range(1, nb):
        b = bodies[bi]
        if b.mass is not None:
            mass[bi], ipos[bi], inertia[bi] = b.mass, b.com, b.inertia
            continue
        ms, cs, Is = [], [], []
        for g in geoms:
            if g.body != bi or g.props is None:
                continue
            m = g.mass if g.mass is not None else g.density * g.props.volume
            if m <= 0:
                continue
            R = quat_to_mat(g.quat)
            scale = m / g.props.volume
            ms.append(m)
            cs.append(g.pos + R @ g.props.center)
            Is.append(R @ (g.props.inertia * scale) @ R.T)
        if not ms:
            continue
        M = float(sum(ms))
        c = sum(m * x for m, x in zip(ms, cs)) / M
        I = np.zeros((3, 3))
        for m, x, Ig in zip(ms, cs, Is):
            d = x - c
            I += Ig + m * (d @ d * np.eye(3) - np.outer(d, d))
        mass[bi], ipos[bi], inertia[bi] = M, c, I
    return mass, ipos, inertia


def contact_pairs(bodies, joints, geoms, exclude, self_collision: bool, hullnum, source: str) -> list:
    """The candidate contact pairs of a model, (kind, geom 1, geom 2, first slot, slots, moving) each:
    every two geoms of different bodies whose contype and conaffinity match, but not two static
    bodies, a body and its parent, or an excluded body pair; ``moving`` pairs (both bodies jointed)
    only with ``self_collision``. Geom type pairs the kernels do not collide are warned about."""
    pairs, skipped = [], set()
    slot = 0

    def compatible(a, b):
        return (a.contype & b.conaffinity) or (b.contype & a.conaffinity)

    def add(kind, g1, g2, nslot, moving=0):
        nonlocal slot
        pairs.append((kind, g1, g2, slot, nslot, moving))
        slot += nslot

    # static bodies: the world and the bodies welded to it (no joint on the way): they never
    # collide with each other, and are nobody's parent for the parent-child filter (as in
    # MuJoCo: a ball falls onto a box of the worldbody and stays there)
    jointed = {j.body for j in joints}
    static = [True] * len(bodies)
    for b in range(1, len(bodies)):
        static[b] = b not in jointed and static[bodies[b].parent]
    for i, gi in enumerate(geoms):
        for k in range(i + 1, len(geoms)):
            gk = geoms[k]
            if gi.body == gk.body or not compatible(gi, gk) or (static[gi.body] and static[gk.body]):
                continue
            moving = int(not (static[gi.body] or static[gk.body]))  # switched by self_collision
            if gi.type == GEOM_PLANE or gk.type == GEOM_PLANE:
                p, o = (i, k) if gi.type == GEOM_PLANE else (k, i)
                if geoms[o].type == GEOM_PLANE:
                    continue
                kind = _PLANE_PAIR[geoms[o].type]
                n = hullnum[o] if kind == PAIR_PLANE_MESH else PAIR_SLOTS[kind]
                add(kind, p, o, n, moving)
                continue
            bi, bk = sorted((gi.body, gk.body))
            if moving and not self_collision:
                continue
            if (not static[bi] and bodies[bk].parent == bi) or (bi, bk) in exclude:
                continue
            key = tuple(sorted((gi.type, gk.type)))
            if key not in _GEOM_PAIR:
                skipped.add(key)
                continue
            kind, swap = _GEOM_PAIR[key]
            g1, g2 = (i, k) if gi.type == key[0] else (k, i)
            if swap:
                g1, g2 = g2, g1
            add(kind, g1, g2, PAIR_SLOTS[kind], moving)
    if skipped:
        names = {v: k for k, v in GEOM_NAMES.items()}
        kinds = ", ".join(f"{names[a]}-{names[b]}" for a, b in sorted(skipped))
        warnings.warn(f"{source}: no collision between geom pairs of type {kinds} "
                      "(tiphys collides planes with everything, and spheres, capsules and boxes "
                      "with each other)", stacklevel=3)
    return pairs


def subtree_mass(bodies, b: int, mass) -> float:
    """The mass of body ``b`` and every body below it."""
    tot = mass[b]
    for c in range(b + 1, len(bodies)):
        p = bodies[c].parent
        while p > b:
            p = bodies[p].parent
        if p == b:
            tot += mass[c]
    return tot


def keyframe_state(name: str, key: dict, nq: int, nv: int, nu: int, qpos0) -> dict:
    """A keyframe's qpos, qvel and ctrl, the model's defaults where it gives none; a size that does
    not fit the model is a ModelError (with the keyframe's source line where known)."""
    out = {}
    for label, n, default in (("qpos", nq, qpos0), ("qvel", nv, np.zeros(nv)), ("ctrl", nu, np.zeros(nu))):
        v = key.get(label)
        v = np.asarray(default if v is None else v, float).ravel()
        if v.size != n:
            raise ModelError(f"keyframe {name!r}: {label} has {v.size} values, the model needs {n}",
                             key.get("line"))
        out[label] = v
    return out
