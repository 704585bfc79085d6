"""Forward kinematics and velocities of one world.

Walks the bodies in topological order and composes each body's joints in order (MuJoCo's rule),
producing body poses, centres of mass, the motion subspace of every dof (``cdof``) and the body
velocities (``cvel``), all as world-frame spatial vectors.
"""

import taichi as ti

from ..layout import (
    BF_IPOS,
    BF_POS,
    BF_QUAT,
    BI_JNTADR,
    BI_JNTNUM,
    BI_PARENT,
    JF_AXIS,
    JF_POS,
    JI_DOFADR,
    JI_QPOSADR,
    JI_TYPE,
    JNT_BALL,
    JNT_FREE,
    JNT_HINGE,
    JNT_SLIDE,
)
from .spatial import (
    func_axis_quat,
    func_quat_mat,
    func_quat_mul,
    func_quat_normalize,
    func_sv,
    func_vec3_at,
    func_vec4_at,
    vec3,
    vec4,
    vec6,
)


@ti.func
def func_add_dof(w, d, s, vel, qvel: ti.template(), cdof: ti.template()):
    """Record dof d's motion subspace s and return the velocity with its contribution added."""
    cdof[w, d] = s
    return vel + s * qvel[w, d]


@ti.func
def func_add_rotation_dofs(w, d0, R, center, vel, qvel: ti.template(), cdof: ti.template()):
    """The three rotational dofs of a ball or free joint: body-frame axes R[:, k] through center."""
    for k in ti.static(range(3)):
        a = vec3(R[0, k], R[1, k], R[2, k])
        s = func_sv(a, center.cross(a))
        cdof[w, d0 + k] = s
        vel += s * qvel[w, d0 + k]
    return vel


@ti.func
def func_kinematics(w, body_i: ti.template(), body_f: ti.template(), jnt_i: ti.template(),
                    jnt_f: ti.template(), qpos: ti.template(), qvel: ti.template(), xpos: ti.template(),
                    xquat: ti.template(), xmat: ti.template(), xipos: ti.template(), cdof: ti.template(),
                    cvel: ti.template()):
    xpos[w, 0] = vec3(0.0)
    xquat[w, 0] = vec4(1.0, 0.0, 0.0, 0.0)
    xmat[w, 0] = ti.Matrix.identity(float, 3)
    xipos[w, 0] = vec3(0.0)
    cvel[w, 0] = vec6(0.0)
    for b in range(1, body_i.shape[0]):
        p = body_i[b, BI_PARENT]
        pos = xpos[w, p] + xmat[w, p] @ func_vec3_at(body_f, b, BF_POS)
        q = func_quat_mul(xquat[w, p], func_vec4_at(body_f, b, BF_QUAT))
        vel = cvel[w, p]
        ja = body_i[b, BI_JNTADR]
        for j in range(ja, ja + body_i[b, BI_JNTNUM]):
            jt = jnt_i[j, JI_TYPE]
            qa = jnt_i[j, JI_QPOSADR]
            da = jnt_i[j, JI_DOFADR]
            jpos = func_vec3_at(jnt_f, j, JF_POS)
            axis = func_vec3_at(jnt_f, j, JF_AXIS)
            if jt == JNT_FREE:
                pos = vec3(qpos[w, qa], qpos[w, qa + 1], qpos[w, qa + 2])
                q = func_quat_normalize(vec4(qpos[w, qa + 3], qpos[w, qa + 4], qpos[w, qa + 5], qpos[w, qa + 6]))
                R = func_quat_mat(q)
                for k in ti.static(range(3)):
                    e = vec3(0.0)
                    e[k] = 1.0
                    vel = func_add_dof(w, da + k, func_sv(vec3(0.0), e), vel, qvel, cdof)
                vel = func_add_rotation_dofs(w, da + 3, R, pos, vel, qvel, cdof)
            elif jt == JNT_BALL:
                anchor = pos + func_quat_mat(q) @ jpos
                q = func_quat_normalize(func_quat_mul(
                    q, func_quat_normalize(vec4(qpos[w, qa], qpos[w, qa + 1], qpos[w, qa + 2], qpos[w, qa + 3]))))
                R = func_quat_mat(q)
                pos = anchor - R @ jpos
                vel = func_add_rotation_dofs(w, da, R, anchor, vel, qvel, cdof)
            elif jt == JNT_HINGE:
                R = func_quat_mat(q)
                # a joint at the body's origin (every joint of the dog) leaves pos where it is: adding
                # R @ 0 = 0 would not change it, so the two rotations of jpos are skipped
                off = jpos[0] != 0.0 or jpos[1] != 0.0 or jpos[2] != 0.0
                anchor = pos
                if off:
                    anchor = pos + R @ jpos
                a = R @ axis
                vel = func_add_dof(w, da, func_sv(a, anchor.cross(a)), vel, qvel, cdof)
                q = func_quat_normalize(func_quat_mul(q, func_axis_quat(axis, qpos[w, qa])))
                pos = anchor
                if off:
                    pos = anchor - func_quat_mat(q) @ jpos
            elif jt == JNT_SLIDE:
                a = func_quat_mat(q) @ axis
                vel = func_add_dof(w, da, func_sv(vec3(0.0), a), vel, qvel, cdof)
                pos = pos + a * qpos[w, qa]
        q = func_quat_normalize(q)
        R = func_quat_mat(q)
        xpos[w, b] = pos
        xquat[w, b] = q
        xmat[w, b] = R
        xipos[w, b] = pos + R @ func_vec3_at(body_f, b, BF_IPOS)
        cvel[w, b] = vel
