"""Forward kinematics and geom extents in numpy, for one configuration (no Taichi needed).

Used to place models on the ground (keyframes), to measure them, and to check the kernels.
"""

from __future__ import annotations

import numpy as np

from .layout import (
    GEOM_BOX,
    GEOM_CAPSULE,
    GEOM_CYLINDER,
    GEOM_ELLIPSOID,
    GEOM_MESH,
    GEOM_SPHERE,
    JNT_BALL,
    JNT_FREE,
    JNT_HINGE,
    JNT_SLIDE,
)
from .rotations import axis_angle_quat, quat_mul, quat_to_mat


def forward_kinematics(model, qpos) -> tuple[np.ndarray, np.ndarray]:
    """Body positions (nbody, 3) and rotation matrices (nbody, 3, 3) for ``qpos`` (nq,)."""
    q = np.asarray(qpos, float)
    nb = model.nbody
    xpos, xquat = np.zeros((nb, 3)), np.zeros((nb, 4))
    xquat[0] = (1, 0, 0, 0)
    for b in range(1, nb):
        p = model.body_parent[b]
        Rp = quat_to_mat(xquat[p])
        pos = xpos[p] + Rp @ model.body_pos[b]
        quat = quat_mul(xquat[p], model.body_quat[b])
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
            t, a = model.jnt_type[j], model.jnt_qposadr[j]
            R = quat_to_mat(quat)
            if t == JNT_FREE:
                pos, quat = q[a:a + 3].copy(), q[a + 3:a + 7] / np.linalg.norm(q[a + 3:a + 7])
            elif t in (JNT_HINGE, JNT_BALL):
                anchor = pos + R @ model.jnt_pos[j]
                dq = axis_angle_quat(model.jnt_axis[j], q[a]) if t == JNT_HINGE else q[a:a + 4] / np.linalg.norm(
                    q[a:a + 4])
                quat = quat_mul(quat, dq)
                pos = anchor - quat_to_mat(quat) @ model.jnt_pos[j]
            elif t == JNT_SLIDE:
                pos = pos + R @ model.jnt_axis[j] * q[a]
        xpos[b], xquat[b] = pos, quat / np.linalg.norm(quat)
    return xpos, np.array([quat_to_mat(x) for x in xquat])


def geom_extent(model, g, xpos, xmat, direction) -> float:
    """max over the geom of (point . direction): its extent along a unit world direction."""
    R = xmat[model.geom_body[g]] @ quat_to_mat(model.geom_quat[g])
    c = xpos[model.geom_body[g]] + xmat[model.geom_body[g]] @ model.geom_pos[g]
    d = np.asarray(direction, float)
    s = model.geom_size[g]
    t = model.geom_type[g]
    dl = R.T @ d
    if t == GEOM_SPHERE:
        return c @ d + s[0]
    if t == GEOM_CAPSULE:
        return c @ d + abs(dl[2]) * s[1] + s[0]
    if t == GEOM_ELLIPSOID:
        return c @ d + np.linalg.norm(s * dl)
    if t == GEOM_BOX:
        return c @ d + np.abs(dl) @ s
    if t == GEOM_CYLINDER:
        return c @ d + abs(dl[2]) * s[1] + s[0] * np.hypot(dl[0], dl[1])
    if t == GEOM_MESH:
        v = np.asarray(model.geom_mesh[g].vertices)
        return float(np.max((v @ R.T + c) @ d))
    return -np.inf


def model_extent(model, qpos, direction) -> float:
    """Extent of all non-world geoms of the model along ``direction`` (m)."""
    xpos, xmat = forward_kinematics(model, qpos)
    return max(geom_extent(model, g, xpos, xmat, direction) for g in range(model.ngeom) if model.geom_body[g] > 0)
