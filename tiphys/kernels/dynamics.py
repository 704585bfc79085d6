"""Smooth dynamics of one world in generalized coordinates: symplectic Euler in momentum form.

With p = M(q) v the generalized momentum, a step solves

    (M(q_n) + h D + h^2 K) v' = p_n + h (f_act + D v_n) + h Q(q_n, v')        (1)
    p_{n+1} = M(q_n) v'   (plus constraint impulses),   q_{n+1} = q_n (+) h v'

where Q = dp/dt from the motion of the joint axes (Q_d = Sdot_d . H_subtree) plus gravity and
external forces. Evaluating Q at the new velocity (a few fixed-point sweeps, reusing one
factorization) makes it the symplectic Euler method, whose energy error stays bounded instead
of drifting as the plain semi-implicit Euler of MuJoCo does. D and K are the damping and
stiffness of joints and position servos, integrated implicitly so stiff PD gains are stable.
M comes from the composite-rigid-body algorithm and is factored as L^T D L along the tree
(Featherstone, RBDA Table 6.3).
"""

import taichi as ti

from ..layout import (
    ACT_MOTOR,
    ACT_THRUST,
    ACT_VELOCITY,
    AF_AXIS,
    AF_CTRLHI,
    AF_CTRLLO,
    AF_FORCEHI,
    AF_FORCELO,
    AF_GEAR,
    AF_SITE,
    AF_TORQUE,
    AI_BODY,
    AI_CTRLLIMITED,
    AI_DOF,
    AI_FORCELIMITED,
    AI_TYPE,
    AW_FSCALE,
    AW_KP,
    AW_KV,
    BF_INERTIA,
    BF_MASS,
    BI_JNTADR,
    BI_JNTNUM,
    BI_PARENT,
    DF_ARMATURE,
    DF_DAMPING,
    DI_ANC,
    DI_BODY,
    DI_DEPTH,
    DI_DESC,
    DI_NDESC,
    DI_PARENT,
    DI_QPOSADR,
    JI_DOFADR,
    JI_TYPE,
    JNT_BALL,
    JNT_FREE,
    WP_DAMPING,
    WP_GRAVITY,
    WP_MASS,
)
from .spatial import func_cross_motion, func_sv, func_vec3_at, mat3, vec3, vec6
from .tree_solve import func_mi, func_tree_solve_lanes

inert13 = ti.types.vector(13, float)


@ti.func
def func_pack_inertia(m, h, J):
    return inert13(m, h[0], h[1], h[2], J[0, 0], J[0, 1], J[0, 2], J[1, 0], J[1, 1], J[1, 2],
                   J[2, 0], J[2, 1], J[2, 2])


@ti.func
def func_inertia_times(I, s):
    """Spatial inertia I (packed m, h = m c, J about the origin) times motion s."""
    m = I[0]
    h = vec3(I[1], I[2], I[3])
    J = mat3([[I[4], I[5], I[6]], [I[7], I[8], I[9]], [I[10], I[11], I[12]]])
    w = vec3(s[0], s[1], s[2])
    v = vec3(s[3], s[4], s[5])
    return func_sv(J @ w + h.cross(v), m * v - h.cross(w))


@ti.func
def func_subtree_sum(w, body_i: ti.template(), a: ti.template()):
    """a[w, b] <- sum of a over the subtree of b (children are numbered after their parents)."""
    nb = body_i.shape[0]
    for k in range(nb - 1):
        b = nb - 1 - k
        p = body_i[b, BI_PARENT]
        if p > 0:
            a[w, p] = a[w, p] + a[w, b]


@ti.func
def func_body_inertias(w, body_i: ti.template(), body_f: ti.template(), world_f: ti.template(),
                       xipos: ti.template(), xmat: ti.template(), binert: ti.template(), crb: ti.template()):
    """binert <- each body's spatial inertia about the world origin; crb <- composite inertias."""
    s = world_f[w, WP_MASS]
    nb = body_i.shape[0]
    binert[w, 0] = inert13(0.0)
    crb[w, 0] = inert13(0.0)
    for b in range(1, nb):
        m = body_f[b, BF_MASS] * s
        Ib = mat3(0.0)
        for r in ti.static(range(3)):
            for c in ti.static(range(3)):
                Ib[r, c] = body_f[b, BF_INERTIA + 3 * r + c] * s
        R = xmat[w, b]
        c = xipos[w, b]
        J = R @ Ib @ R.transpose() + m * (c.dot(c) * ti.Matrix.identity(float, 3) - c.outer_product(c))
        binert[w, b] = func_pack_inertia(m, m * c, J)
        crb[w, b] = binert[w, b]
    func_subtree_sum(w, body_i, crb)


@ti.func
def func_crba(w, dof_i: ti.template(), dof_f: ti.template(), cdof: ti.template(), crb: ti.template(),
              M: ti.template()):
    """M <- joint-space inertia (lower triangle, tree sparsity) plus armature, unfactored: for the
    momentum of a velocity set from outside (the step itself uses func_mass_factor)."""
    nv = dof_i.shape[0]
    for i in range(nv):
        F = func_inertia_times(crb[w, dof_i[i, DI_BODY]], cdof[w, i])
        j = i
        while j >= 0:
            M[func_mi(w, nv, i, j)] = cdof[w, j].dot(F)
            j = dof_i[j, DI_PARENT]
        M[func_mi(w, nv, i, i)] = M[func_mi(w, nv, i, i)] + dof_f[i, DF_ARMATURE]


@ti.func
def func_momentum(w, dof_i: ti.template(), M: ti.template(), qvel: ti.template(), mom: ti.template()):
    """mom <- M qvel (used when the velocity was set from outside, so no momentum is known)."""
    nv = dof_i.shape[0]
    for i in range(nv):
        mom[w, i] = M[func_mi(w, nv, i, i)] * qvel[w, i]
    for i in range(nv):
        j = dof_i[i, DI_PARENT]
        while j >= 0:
            mom[w, i] = mom[w, i] + M[func_mi(w, nv, i, j)] * qvel[w, j]
            mom[w, j] = mom[w, j] + M[func_mi(w, nv, i, j)] * qvel[w, i]
            j = dof_i[j, DI_PARENT]


@ti.func
def func_thrust(w, u, act_i: ti.template(), act_f: ti.template(), act_w: ti.template(), ctrl: ti.template()):
    """Actuator u's thrust (N, along its axis) in world w: k c|c| for the rotor speed c (clipped to
    its control range), clipped to its force range, times the world's strength factor."""
    c = ctrl[w, u]
    if act_i[u, AI_CTRLLIMITED] != 0:
        c = ti.min(ti.max(c, act_f[u, AF_CTRLLO]), act_f[u, AF_CTRLHI])
    f = act_f[u, AF_GEAR] * c * ti.abs(c)
    if act_i[u, AI_FORCELIMITED] != 0:
        f = ti.min(ti.max(f, act_f[u, AF_FORCELO]), act_f[u, AF_FORCEHI])
    return f * act_w[w, u, AW_FSCALE]


@ti.func
def func_gravity_forces(w, body_i: ti.template(), dof_i: ti.template(), world_f: ti.template(),
                        xipos: ti.template(), xfrc: ti.template(), xfrc_fluid: ti.template(), cdof: ti.template(),
                        binert: ti.template(), cfrc: ti.template(), qfrc: ti.template(), act_i: ti.template(),
                        act_f: ti.template(), act_w: ti.template(), ctrl: ti.template(), xpos: ti.template(),
                        xmat: ti.template()):
    """qfrc <- generalized gravity, applied, fluid and thrust body forces (constant during the step)."""
    g = func_vec3_at(world_f, w, WP_GRAVITY)
    nb = body_i.shape[0]
    for b in range(1, nb):
        m = binert[w, b][0]
        F = vec3(xfrc[w, b, 0] + xfrc_fluid[w, b, 0], xfrc[w, b, 1] + xfrc_fluid[w, b, 1],
                 xfrc[w, b, 2] + xfrc_fluid[w, b, 2]) + m * g
        T = vec3(xfrc[w, b, 3] + xfrc_fluid[w, b, 3], xfrc[w, b, 4] + xfrc_fluid[w, b, 4],
                 xfrc[w, b, 5] + xfrc_fluid[w, b, 5])
        cfrc[w, b] = func_sv(T + xipos[w, b].cross(F), F)
    for u in range(act_i.shape[0]):
        if act_i[u, AI_TYPE] == ACT_THRUST:  # a rotor: its thrust at its point, its reaction about its axis
            b = act_i[u, AI_BODY]
            a = xmat[w, b] @ func_vec3_at(act_f, u, AF_AXIS)
            p = xpos[w, b] + xmat[w, b] @ func_vec3_at(act_f, u, AF_SITE)
            F = func_thrust(w, u, act_i, act_f, act_w, ctrl) * a
            cfrc[w, b] = cfrc[w, b] + func_sv(p.cross(F) - act_f[u, AF_TORQUE] * F, F)
    func_subtree_sum(w, body_i, cfrc)
    for d in range(dof_i.shape[0]):
        qfrc[w, d] = cdof[w, d].dot(cfrc[w, dof_i[d, DI_BODY]])


@ti.func
def func_axis_forces(w, maxv: ti.template(), body_i: ti.template(), jnt_i: ti.template(), dof_i: ti.template(),
                     cdof: ti.template(), binert: ti.template(), v):
    """Q_d = Sdot_d . H_subtree(d) for the thread-local velocity v (nv entries) of world w: one
    lane of func_axis_forces_lanes."""
    qs = func_axis_forces_lanes((w,), maxv, body_i, jnt_i, dof_i, cdof, binert, [v])
    return qs[0]


@ti.func
def func_axis_forces_lanes(ws: ti.template(), maxv: ti.template(), body_i: ti.template(), jnt_i: ti.template(),
                           dof_i: ti.template(), cdof: ti.template(), binert: ti.template(), vs: ti.template()):
    """Q_d = Sdot_d . H_subtree(d) for the thread-local velocities vs[l] (nv entries) of worlds
    ws[l], returned as a list of thread-local vectors: the rate of change of the momentum p_d
    caused by the motion of the joint axes (centrifugal and Coriolis effects).

    Sdot = (velocity of the frame carrying the axis) x axis: the frame before the joint for
    hinges and slides, the body itself for the body-frame axes of ball and free joints. The body
    velocities, momenta and Sdot live in thread-local arrays, 6 entries per body or dof: nothing is
    stored to an ndarray, after which the compiler would reload every array's address. Several
    worlds (lanes) go through the tree together: they share its index loads and their chains of
    dependent arithmetic overlap; each lane gets the operations of a lone world in the same order."""
    nl = ti.static(len(ws))
    nb = body_i.shape[0]
    V = [ti.Vector([0.0] * (6 * maxv)) for _ in ti.static(range(nl))]  # body velocities (body 0 stays zero)
    H = [ti.Vector([0.0] * (6 * maxv)) for _ in ti.static(range(nl))]  # body momenta, then subtree sums
    S = [ti.Vector([0.0] * (6 * maxv)) for _ in ti.static(range(nl))]  # Sdot of every dof
    for b in range(1, nb):
        p = body_i[b, BI_PARENT]
        vb = [vec6(V[l][6 * p], V[l][6 * p + 1], V[l][6 * p + 2], V[l][6 * p + 3], V[l][6 * p + 4], V[l][6 * p + 5])
              for l in ti.static(range(nl))]
        ja = body_i[b, BI_JNTADR]
        for j in range(ja, ja + body_i[b, BI_JNTNUM]):
            jt = jnt_i[j, JI_TYPE]
            da = jnt_i[j, JI_DOFADR]
            # the joint's dofs da .. da + n - 1, of which the first r0 have axes fixed in the frame
            # before the joint (a hinge's or slide's one, a free joint's translations) and the rest
            # axes turning with the body (a ball's or free joint's rotations): Sdot of the former
            # from the velocity before the joint's motion is added, of the latter after. One copy
            # of the loop for every kind of joint (the kernel's size is start-up time)
            n, r0 = 1, 1
            if jt == JNT_FREE:
                n, r0 = 6, 3
            elif jt == JNT_BALL:
                n, r0 = 3, 0
            for part in range(2):
                lo, hi = 0, r0
                if part == 1:
                    lo, hi = r0, n
                for k in range(lo, hi):
                    for l in ti.static(range(nl)):
                        sd = func_cross_motion(vb[l], cdof[ws[l], da + k])
                        for c in ti.static(range(6)):
                            S[l][6 * (da + k) + c] = sd[c]
                if part == 0:
                    for k in range(n):
                        for l in ti.static(range(nl)):
                            vb[l] += cdof[ws[l], da + k] * vs[l][da + k]
        for l in ti.static(range(nl)):
            hb = func_inertia_times(binert[ws[l], b], vb[l])
            for c in ti.static(range(6)):
                V[l][6 * b + c] = vb[l][c]
                H[l][6 * b + c] = hb[c]
    for k in range(nb - 1):
        b = nb - 1 - k
        p = body_i[b, BI_PARENT]
        if p > 0:
            for l in ti.static(range(nl)):
                for c in ti.static(range(6)):
                    H[l][6 * p + c] = H[l][6 * p + c] + H[l][6 * b + c]
    q = [ti.Vector([0.0] * maxv) for _ in ti.static(range(nl))]
    for d in range(dof_i.shape[0]):
        b = dof_i[d, DI_BODY]
        for l in ti.static(range(nl)):
            acc = 0.0
            for c in ti.static(range(6)):
                acc += S[l][6 * d + c] * H[l][6 * b + c]
            q[l][d] = acc
    return q


@ti.func
def func_actuation(w, h, dof_i: ti.template(), dof_f: ti.template(), act_i: ti.template(),
                   act_f: ti.template(), act_w: ti.template(), world_f: ti.template(), qpos: ti.template(),
                   qvel: ti.template(), ctrl: ti.template(), qfrc_applied: ti.template(), rhs: ti.template(),
                   adiag: ti.template(), act_force: ti.template()):
    """rhs <- h (actuator + applied forces at (q, v) + D v), adiag <- h D + h^2 K: the implicit
    part of (1). A servo that saturates gives a constant force and nothing implicit."""
    dscale = world_f[w, WP_DAMPING]
    for d in range(dof_i.shape[0]):
        rhs[w, d] = h * qfrc_applied[w, d]
        adiag[w, d] = h * dof_f[d, DF_DAMPING] * dscale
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
                rhs[w, d] = rhs[w, d] + h * g * f
            elif act_i[u, AI_TYPE] == ACT_VELOCITY:
                kv = act_w[w, u, AW_KV]
                f = kv * (c - g * qvel[w, d])
                if limited and (f < lo or f > hi):
                    f = ti.min(ti.max(f, lo), hi)
                    rhs[w, d] = rhs[w, d] + h * g * f
                else:  # -kv g qd is implicit (the damping kv g^2 in the matrix), as a position servo's
                    rhs[w, d] = rhs[w, d] + h * g * kv * c
                    adiag[w, d] = adiag[w, d] + h * kv * g * g
            else:
                kp = act_w[w, u, AW_KP]
                kv = act_w[w, u, AW_KV]
                qd = qvel[w, d]
                f = kp * (c - g * qpos[w, dof_i[d, DI_QPOSADR]]) - kv * g * qd
                if limited and (f < lo or f > hi):
                    f = ti.min(ti.max(f, lo), hi)
                    rhs[w, d] = rhs[w, d] + h * g * f
                else:
                    # the -kv qd in f and the +h kv qd from "D v_n" cancel: only the spring remains
                    rhs[w, d] = rhs[w, d] + h * g * kp * (c - g * qpos[w, dof_i[d, DI_QPOSADR]])
                    adiag[w, d] = adiag[w, d] + (h * kv + h * h * kp) * g * g
            act_force[w, u] = f
        elif act_i[u, AI_TYPE] == ACT_THRUST:
            act_force[w, u] = func_thrust(w, u, act_i, act_f, act_w, ctrl)  # its force enters as a body force


@ti.func
def func_mass_factor(w, maxv: ti.template(), dof_i: ti.template(), dof_f: ti.template(), cdof: ti.template(),
                     crb: ti.template(), adiag: ti.template(), M: ti.template()):
    """M <- the L^T D L factor of (CRBA's joint-space inertia + armature + adiag) along the tree:
    D^-1 on the diagonal (the solves multiply by it), L below it. Left-looking, from the leaves: row
    i is built from the composite inertias, takes the updates of its (already factored) descendants
    in a thread-local copy and is written once. Nothing is stored while a row is worked on, so the
    compiler keeps the arrays' addresses in registers instead of reloading them after every store
    (as the right-looking form, which updates every ancestor's row in place, had to)."""
    nv = dof_i.shape[0]
    piv = ti.Vector([0.0] * maxv)  # D of the rows done
    for ii in range(nv):
        i = nv - 1 - ii
        di = dof_i[i, DI_DEPTH]
        F = func_inertia_times(crb[w, dof_i[i, DI_BODY]], cdof[w, i])
        r = ti.Vector([0.0] * maxv)  # r[0]: the diagonal, r[1 + t]: the column of the t-th ancestor
        r[0] = cdof[w, i].dot(F) + dof_f[i, DF_ARMATURE] + adiag[w, i]
        for t in range(di):
            r[1 + t] = cdof[w, dof_i[i, DI_ANC + t]].dot(F)
        d0 = dof_i[i, DI_DESC]
        for q in range(dof_i[i, DI_NDESC]):
            k = dof_i[i, d0 + q]
            s = dof_i[k, DI_DEPTH] - di  # i is k's ancestor number s - 1, i's own follow it
            lki = M[func_mi(w, nv, k, i)]
            c = lki * piv[k]
            r[0] = r[0] - c * lki
            for t in range(di):
                r[1 + t] = r[1 + t] - c * M[func_mi(w, nv, k, dof_i[k, DI_ANC + s + t])]
        piv[i] = r[0]
        dinv = 1.0 / r[0]
        M[func_mi(w, nv, i, i)] = dinv
        for t in range(di):
            M[func_mi(w, nv, i, dof_i[i, DI_ANC + t])] = r[1 + t] * dinv


@ti.func
def func_symplectic(ws: ti.template(), h, sweeps, maxv: ti.template(), body_i: ti.template(), jnt_i: ti.template(),
                    dof_i: ti.template(), cdof: ti.template(), binert: ti.template(), M: ti.template(),
                    qvel: ti.template(), rhs: ti.template(), vnew: ti.template(), vaux: ti.template()):
    """For each world w of ws (lanes, see func_axis_forces_lanes): vnew[w, 0, :] <- v' of (1) by
    ``sweeps`` fixed-point sweeps v <- M^-1 (rhs + h Q(v)) from v_n = qvel, with the factor of
    func_mass_factor; vaux[w, 0, :] <- Q at the last sweep's velocity (the new momentum
    needs it). The iterates stay thread-local throughout."""
    nl = ti.static(len(ws))
    nv = dof_i.shape[0]
    x = [ti.Vector([0.0] * maxv) for _ in ti.static(range(nl))]
    for d in range(nv):
        for l in ti.static(range(nl)):
            x[l][d] = qvel[ws[l], d]
    q = [ti.Vector([0.0] * maxv) for _ in ti.static(range(nl))]
    for _ in range(sweeps):
        qn = func_axis_forces_lanes(ws, maxv, body_i, jnt_i, dof_i, cdof, binert, x)
        for d in range(nv):
            for l in ti.static(range(nl)):
                q[l][d] = qn[l][d]
                x[l][d] = rhs[ws[l], d] + h * qn[l][d]
        func_tree_solve_lanes(ws, dof_i, M, x)
    for d in range(nv):
        for l in ti.static(range(nl)):
            vnew[ws[l], 0, d] = x[l][d]
            vaux[ws[l], 0, d] = q[l][d]
