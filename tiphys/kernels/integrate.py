"""Position integration and the divergence guard of one world."""

import taichi as ti

from ..layout import JI_DOFADR, JI_QPOSADR, JI_TYPE, JNT_BALL, JNT_FREE, RF_LAMBDA
from .spatial import func_quat_integrate, vec3, vec4


@ti.func
def func_velocity_ok(w, nv, max_speed, vnew: ti.template()) -> int:
    """1 when every component of the new velocity is finite and below max_speed."""
    ok = 1
    for d in range(nv):
        if not (ti.abs(vnew[w, 0, d]) <= max_speed):  # false for NaN and inf too
            ok = 0
    return ok


@ti.func
def func_integrate(w, h, jnt_i: ti.template(), qpos: ti.template(), qvel: ti.template(),
                   vnew: ti.template()):
    """qvel <- vnew; qpos <- qpos (+) h qvel, on the quaternion manifold for free and ball joints."""
    nv = qvel.shape[1]
    for d in range(nv):
        qvel[w, d] = vnew[w, 0, d]
    for j in range(jnt_i.shape[0]):
        jt = jnt_i[j, JI_TYPE]
        qa = jnt_i[j, JI_QPOSADR]
        da = jnt_i[j, JI_DOFADR]
        if jt == JNT_FREE:
            for k in ti.static(range(3)):
                qpos[w, qa + k] = qpos[w, qa + k] + h * qvel[w, da + k]
            q = vec4(qpos[w, qa + 3], qpos[w, qa + 4], qpos[w, qa + 5], qpos[w, qa + 6])
            q = func_quat_integrate(q, vec3(qvel[w, da + 3], qvel[w, da + 4], qvel[w, da + 5]), h)
            for k in ti.static(range(4)):
                qpos[w, qa + 3 + k] = q[k]
        elif jt == JNT_BALL:
            q = vec4(qpos[w, qa], qpos[w, qa + 1], qpos[w, qa + 2], qpos[w, qa + 3])
            q = func_quat_integrate(q, vec3(qvel[w, da], qvel[w, da + 1], qvel[w, da + 2]), h)
            for k in ti.static(range(4)):
                qpos[w, qa + k] = q[k]
        else:
            qpos[w, qa] = qpos[w, qa] + h * qvel[w, da]


@ti.func
def func_new_momentum(w, h, nrow, maxv: ti.template(), rhs: ti.template(), vaux: ti.template(),
                      adiag: ti.template(), J: ti.template(), row_f: ti.template(), vnew: ti.template(),
                      mom: ti.template()):
    """p_{n+1} = M(q_n) v' = rhs + h Q + J^T lambda - (h D + h^2 K) v' (summed thread-local)."""
    nv = mom.shape[1]
    p = ti.Vector([0.0] * maxv)
    for d in range(nv):
        p[d] = rhs[w, d] + h * vaux[w, 0, d] - adiag[w, d] * vnew[w, 0, d]
    for r in range(nrow):
        lam = row_f[w, r, RF_LAMBDA]
        for d in range(J.shape[2]):  # maxv columns, zero past nv: vectorises (see func_pgs)
            p[d] = p[d] + J[w, r, d] * lam
    for d in range(nv):
        mom[w, d] = p[d]
