"""Smooth dynamics of one world in generalized coordinates.

RNEA gives the bias forces (gravity, Coriolis, centrifugal, external body forces); the
composite-rigid-body algorithm gives the joint-space inertia M; actuators and joint damping
are integrated implicitly (their stiffness and damping are added to M), so stiff PD servos are
stable at the model's timestep. M is factored as L^T D L with the sparsity of the kinematic
tree (Featherstone, RBDA Table 6.3) and the unconstrained velocity follows.
"""

import taichi as ti

from ..layout import (
    ACT_MOTOR,
    AF_CTRLHI,
    AF_CTRLLO,
    AF_FORCEHI,
    AF_FORCELO,
    AF_GEAR,
    AI_CTRLLIMITED,
    AI_DOF,
    AI_FORCELIMITED,
    AI_TYPE,
    AW_FSCALE,
    AW_KP,
    AW_KV,
    BF_INERTIA,
    BF_MASS,
    BI_DOFADR,
    BI_DOFNUM,
    BI_PARENT,
    DF_ARMATURE,
    DF_DAMPING,
    DI_BODY,
    DI_PARENT,
    DI_QPOSADR,
    WP_DAMPING,
    WP_GRAVITY,
    WP_MASS,
)
from .spatial import (
    func_ang,
    func_cross_force,
    func_inertia_mul,
    func_lin,
    func_sv,
    func_vec3_at,
    mat3,
    vec3,
)


@ti.func
def func_body_inertia(w, b, body_f: ti.template(), world_f: ti.template(), xipos: ti.template(),
                      xmat: ti.template()):
    """Spatial inertia (m, h, J about the world origin) of body b alone."""
    s = world_f[w, WP_MASS]
    m = body_f[b, BF_MASS] * s
    Ib = mat3(0.0)
    for r in ti.static(range(3)):
        for c in ti.static(range(3)):
            Ib[r, c] = body_f[b, BF_INERTIA + 3 * r + c] * s
    R = xmat[w, b]
    c = xipos[w, b]
    J = R @ Ib @ R.transpose() + m * (c.dot(c) * ti.Matrix.identity(float, 3) - c.outer_product(c))
    return m, m * c, J


@ti.func
def func_rnea_bias(w, body_i: ti.template(), body_f: ti.template(), dof_i: ti.template(),
                   world_f: ti.template(), qvel: ti.template(), xipos: ti.template(), xmat: ti.template(),
                   xfrc: ti.template(), cdof: ti.template(), cdofdot: ti.template(), cvel: ti.template(),
                   cacc: ti.template(), cfrc: ti.template(), crb_m: ti.template(), crb_h: ti.template(),
                   crb_J: ti.template(), qfrc: ti.template()):
    """qfrc <- -(C(q, qdot) + g(q)) + J^T f_ext; also fills the single-body inertias crb_*."""
    g = func_vec3_at(world_f, w, WP_GRAVITY)
    cacc[w, 0] = func_sv(vec3(0.0), -g)  # gravity enters as an upward acceleration of the world
    nb = body_i.shape[0]
    for b in range(1, nb):
        a = cacc[w, body_i[b, BI_PARENT]]
        da = body_i[b, BI_DOFADR]
        for d in range(da, da + body_i[b, BI_DOFNUM]):
            a += cdofdot[w, d] * qvel[w, d]
        cacc[w, b] = a
        m, h, J = func_body_inertia(w, b, body_f, world_f, xipos, xmat)
        crb_m[w, b] = m
        crb_h[w, b] = h
        crb_J[w, b] = J
        v = cvel[w, b]
        f = func_inertia_mul(m, h, J, a) + func_cross_force(v, func_inertia_mul(m, h, J, v))
        F = vec3(xfrc[w, b, 0], xfrc[w, b, 1], xfrc[w, b, 2])
        T = vec3(xfrc[w, b, 3], xfrc[w, b, 4], xfrc[w, b, 5])
        cfrc[w, b] = f - func_sv(T + xipos[w, b].cross(F), F)
    for k in range(nb - 1):
        b = nb - 1 - k
        p = body_i[b, BI_PARENT]
        if p > 0:
            cfrc[w, p] += cfrc[w, b]
    for d in range(dof_i.shape[0]):
        qfrc[w, d] = -cdof[w, d].dot(cfrc[w, dof_i[d, DI_BODY]])


@ti.func
def func_crba(w, body_i: ti.template(), dof_i: ti.template(), dof_f: ti.template(), cdof: ti.template(),
              crb_m: ti.template(), crb_h: ti.template(), crb_J: ti.template(), M: ti.template()):
    """M <- joint-space inertia (lower triangle on the tree's sparsity) plus armature."""
    nb = body_i.shape[0]
    for k in range(nb - 1):
        b = nb - 1 - k
        p = body_i[b, BI_PARENT]
        if p > 0:
            crb_m[w, p] += crb_m[w, b]
            crb_h[w, p] += crb_h[w, b]
            crb_J[w, p] += crb_J[w, b]
    for i in range(dof_i.shape[0]):
        b = dof_i[i, DI_BODY]
        F = func_inertia_mul(crb_m[w, b], crb_h[w, b], crb_J[w, b], cdof[w, i])
        j = i
        while j >= 0:
            M[w, i, j] = cdof[w, j].dot(F)
            j = dof_i[j, DI_PARENT]
        M[w, i, i] += dof_f[i, DF_ARMATURE]


@ti.func
def func_actuation(w, h, dof_i: ti.template(), dof_f: ti.template(), act_i: ti.template(),
                   act_f: ti.template(), act_w: ti.template(), world_f: ti.template(),
                   qpos: ti.template(), qvel: ti.template(), ctrl: ti.template(), qfrc_applied: ti.template(),
                   qfrc: ti.template(), M: ti.template(), act_force: ti.template()):
    """Add joint damping, actuator and applied forces to qfrc; their stiffness and damping go
    into M (implicit Euler: (M + h D + h^2 K) dv = h (f - h K v))."""
    dscale = world_f[w, WP_DAMPING]
    for d in range(dof_i.shape[0]):
        damp = dof_f[d, DF_DAMPING] * dscale
        qfrc[w, d] += qfrc_applied[w, d] - damp * qvel[w, d]
        M[w, d, d] += h * damp
    for u in range(act_i.shape[0]):
        d = act_i[u, AI_DOF]
        if d >= 0:
            g = act_f[u, AF_GEAR]
            c = ctrl[w, u]
            if act_i[u, AI_CTRLLIMITED] != 0:
                c = ti.min(ti.max(c, act_f[u, AF_CTRLLO]), act_f[u, AF_CTRLHI])
            lo = act_f[u, AF_FORCELO] * act_w[w, u, AW_FSCALE]
            hi = act_f[u, AF_FORCEHI] * act_w[w, u, AW_FSCALE]
            limited = act_i[u, AI_FORCELIMITED] != 0
            f = c
            if act_i[u, AI_TYPE] == ACT_MOTOR:
                if limited:
                    f = ti.min(ti.max(f, lo), hi)
                qfrc[w, d] += g * f
            else:
                kp = act_w[w, u, AW_KP]
                kv = act_w[w, u, AW_KV]
                qd = qvel[w, d]
                f = kp * (c - g * qpos[w, dof_i[d, DI_QPOSADR]]) - kv * g * qd
                if limited and (f < lo or f > hi):
                    # saturated: a constant force, nothing to integrate implicitly
                    f = ti.min(ti.max(f, lo), hi)
                    qfrc[w, d] += g * f
                else:
                    qfrc[w, d] += g * f - h * kp * g * g * qd
                    M[w, d, d] += (h * kv + h * h * kp) * g * g
            act_force[w, u] = f


@ti.func
def func_factor(w, dof_i: ti.template(), M: ti.template()):
    """In-place L^T D L factorization of M along the tree (D on the diagonal, L below it)."""
    nv = dof_i.shape[0]
    for kk in range(nv):
        k = nv - 1 - kk
        i = dof_i[k, DI_PARENT]
        while i >= 0:
            a = M[w, k, i] / M[w, k, k]
            j = i
            while j >= 0:
                M[w, i, j] -= M[w, k, j] * a
                j = dof_i[j, DI_PARENT]
            M[w, k, i] = a
            i = dof_i[i, DI_PARENT]


@ti.func
def func_solve(w, r, dof_i: ti.template(), M: ti.template(), x: ti.template()):
    """x[w, r, :] <- M^-1 x[w, r, :] with the factor from func_factor."""
    nv = dof_i.shape[0]
    for kk in range(nv):
        k = nv - 1 - kk
        i = dof_i[k, DI_PARENT]
        while i >= 0:
            x[w, r, i] -= M[w, k, i] * x[w, r, k]
            i = dof_i[i, DI_PARENT]
    for k in range(nv):
        x[w, r, k] /= M[w, k, k]
    for k in range(nv):
        i = dof_i[k, DI_PARENT]
        while i >= 0:
            x[w, r, k] -= M[w, k, i] * x[w, r, i]
            i = dof_i[i, DI_PARENT]


@ti.func
def func_unconstrained_velocity(w, h, dof_i: ti.template(), qvel: ti.template(), qfrc: ti.template(),
                                M: ti.template(), vnew: ti.template()):
    """vnew <- qvel + h M^-1 qfrc (vnew is (W, 1, nv) so that func_solve can work on it)."""
    for d in range(dof_i.shape[0]):
        vnew[w, 0, d] = h * qfrc[w, d]
    func_solve(w, 0, dof_i, M, vnew)
    for d in range(dof_i.shape[0]):
        vnew[w, 0, d] += qvel[w, d]


__all__ = ["func_rnea_bias", "func_crba", "func_actuation", "func_factor", "func_solve",
           "func_unconstrained_velocity", "func_ang", "func_lin"]
