"""Constraint rows of one world and their projected Gauss-Seidel solution.

Rows are velocity-level: contact normals (J v >= target, impulse >= 0), two friction rows per
contact (impulse inside the Coulomb disk mu * normal impulse) and joint limits (one-sided).
For each row r the solver keeps J_r and Y_r = M^-1 J_r^T, so an impulse change dl updates the velocity
as v += Y_r dl in O(nv); Y_r is solved only once the row needs an impulse. Penetration is
corrected by a Baumgarte bias beyond a small slop; separated but close contacts are speculative
(they allow the gap to close, not to overlap).
"""

import taichi as ti

from ..layout import (
    BI_LASTDOF,
    CF_MU,
    CF_NORMAL,
    CF_POINT,
    CF_SEP,
    CI_BODY1,
    CI_BODY2,
    CI_SLOT,
    DI_ANC,
    DI_DEPTH,
    JF_HI,
    JF_LO,
    JI_DOFADR,
    JI_LIMITED,
    JI_QPOSADR,
    RF_DIAG,
    RF_INV,
    RF_LAMBDA,
    RF_MU,
    RF_TARGET,
    WP_LIMITS,
)
from .spatial import func_ang, func_lin, func_tangents
from .tree_solve import func_tree_solve3


@ti.func
def func_point_jacobian3(w, j0: ti.template(), j1: ti.template(), j2: ti.template(), body, p, n, t1, t2, sign,
                         body_i: ti.template(), dof_i: ti.template(), cdof: ti.template()):
    """j_k += sign * dir_k . (d p_body / d qdot) for the point p fixed to ``body`` and the directions
    n, t1, t2 (a contact's normal and tangents; j0..j2 thread-local, by reference): one walk of the
    body's path to the root, forming the point's velocity per unit of each dof, lin + ang x p,
    once for the three rows."""
    last = body_i[body, BI_LASTDOF]
    if last >= 0:
        for t in range(-1, dof_i[last, DI_DEPTH]):
            d = last if t < 0 else dof_i[last, DI_ANC + t]
            s = cdof[w, d]
            u = func_lin(s) + func_ang(s).cross(p)
            j0[d] = j0[d] + sign * n.dot(u)
            j1[d] = j1[d] + sign * t1.dot(u)
            j2[d] = j2[d] + sign * t2.dot(u)


@ti.func
def func_target(sep, h, erp, slop, max_push):
    """Required separating velocity: close at most the gap, push out a fraction of the overlap
    (no faster than max_push, so a deep initial overlap does not launch the body)."""
    t = -sep / h
    if sep < 0:
        t = ti.min(erp * ti.max(-sep - slop, 0.0) / h, max_push)
    return t


@ti.func
def func_store_j(w, r, jr, J: ti.template(), row_f: ti.template()):
    """Store J_r = jr (built thread-local: an ndarray would be reloaded after every store) and mark
    the row unsolved (diagonal 0): its Y_r and diagonal wait until it first needs an impulse
    (func_solve_rows, from func_pgs). Rows have maxv columns, zero past nv."""
    for d in range(J.shape[2]):
        J[w, r, d] = jr[d]
    row_f[w, r, RF_DIAG] = 0.0


@ti.func
def func_store_y(w, r, nr, y0, y1, y2, J: ti.template(), Y: ti.template(), row_f: ti.template()):
    """Store Y_{r+q} = y_q (= M^-1 J_{r+q}^T) for q < nr and each row's diagonal J Y (> 0: the row
    is solved); a loop over the rows, not a copy per row (the kernel's size is start-up time)."""
    ncol = J.shape[2]
    for q in range(nr):
        for d in range(ncol):
            Y[w, r + q, d] = ti.select(q == 0, y0[d], ti.select(q == 1, y1[d], y2[d]))
        a = 0.0
        for d in range(ncol):
            a += J[w, r + q, d] * Y[w, r + q, d]  # over the stored rows, as the solves read them
        a = ti.max(a, 1e-12)
        row_f[w, r + q, RF_DIAG] = a
        row_f[w, r + q, RF_INV] = 1.0 / a


@ti.func
def func_solve_rows(w, r, nr, maxv: ti.template(), dof_i: ti.template(), M: ti.template(), J: ti.template(),
                    Y: ti.template(), row_f: ti.template()):
    """Y and the diagonals of rows r .. r + nr - 1 from their stored J, in one tree solve: a
    contact's three (normal and tangents, nr = 3) or a joint limit's one (nr = 1, solved with two
    zero vectors beside it, which leave its own operations as a lone solve's). One routine for
    both, called from one place (func_pgs): each inlined copy of a tree solve and its stores is
    about a twelfth of the step kernel that LLVM compiles again at every start-up."""
    j0 = ti.Vector([0.0] * maxv)
    j1 = ti.Vector([0.0] * maxv)
    j2 = ti.Vector([0.0] * maxv)
    for d in range(J.shape[2]):
        j0[d] = J[w, r, d]
    if nr == 3:
        for d in range(J.shape[2]):
            j1[d] = J[w, r + 1, d]
            j2[d] = J[w, r + 2, d]
    y0, y1, y2 = func_tree_solve3(w, dof_i, M, j0, j1, j2)
    func_store_y(w, r, nr, y0, y1, y2, J, Y, row_f)


@ti.func
def func_build_rows(w, ncon, h, erp, slop, ang_margin, warm, max_push, maxv: ti.template(), body_i: ti.template(),
                    dof_i: ti.template(), jnt_i: ti.template(), jnt_f: ti.template(), world_f: ti.template(),
                    qpos: ti.template(), cdof: ti.template(), con_f: ti.template(), con_i: ti.template(),
                    slot_lam: ti.template(), J: ti.template(), row_f: ti.template(), lim_dof: ti.template()) -> int:
    """Rows 0..3*ncon-1 for contacts, then one row per joint near a limit; returns the row count.
    Each row's J, warm-start impulse and target; Y waits until the row needs it (func_pgs)."""
    for c in range(ncon):
        p = ti.Vector([con_f[w, c, CF_POINT], con_f[w, c, CF_POINT + 1], con_f[w, c, CF_POINT + 2]])
        n = ti.Vector([con_f[w, c, CF_NORMAL], con_f[w, c, CF_NORMAL + 1], con_f[w, c, CF_NORMAL + 2]])
        t1, t2 = func_tangents(n)
        b1 = con_i[w, c, CI_BODY1]
        b2 = con_i[w, c, CI_BODY2]
        slot = con_i[w, c, CI_SLOT]
        j0 = ti.Vector([0.0] * maxv)
        j1 = ti.Vector([0.0] * maxv)
        j2 = ti.Vector([0.0] * maxv)
        for side in range(2):  # a loop, not two calls: one copy in the kernel
            func_point_jacobian3(w, j0, j1, j2, b2 if side == 0 else b1, p, n, t1, t2, 1.0 if side == 0 else -1.0,
                                 body_i, dof_i, cdof)
        func_store_j(w, 3 * c, j0, J, row_f)
        func_store_j(w, 3 * c + 1, j1, J, row_f)
        func_store_j(w, 3 * c + 2, j2, J, row_f)
        for k in ti.static(range(3)):
            r = 3 * c + k
            row_f[w, r, RF_LAMBDA] = warm * slot_lam[w, slot, k]
            row_f[w, r, RF_MU] = con_f[w, c, CF_MU]
            row_f[w, r, RF_TARGET] = 0.0
            if k == 0:
                row_f[w, r, RF_TARGET] = func_target(con_f[w, c, CF_SEP], h, erp, slop, max_push)
    nrow = 3 * ncon
    widen = world_f[w, WP_LIMITS]  # 0: no limits, 1: the model's, else the range's half-width times this
    if widen > 0.0:
        for j in range(jnt_i.shape[0]):
            if jnt_i[j, JI_LIMITED] != 0 and nrow < J.shape[1]:
                q = qpos[w, jnt_i[j, JI_QPOSADR]]
                lo_q, hi_q = jnt_f[j, JF_LO], jnt_f[j, JF_HI]
                if widen != 1.0:  # the model's range bit for bit when not widened
                    mid, half = 0.5 * (lo_q + hi_q), 0.5 * widen * (hi_q - lo_q)
                    lo_q, hi_q = mid - half, mid + half
                lo = q - lo_q
                hi = hi_q - q
                sep = lo
                sign = 1.0
                if hi < lo:
                    sep = hi
                    sign = -1.0
                if sep < ang_margin:
                    d0 = jnt_i[j, JI_DOFADR]
                    jr = ti.Vector([0.0] * maxv)
                    jr[d0] = sign
                    func_store_j(w, nrow, jr, J, row_f)
                    row_f[w, nrow, RF_LAMBDA] = 0.0
                    row_f[w, nrow, RF_MU] = 0.0
                    row_f[w, nrow, RF_TARGET] = func_target(sep, h, erp, slop, max_push)
                    lim_dof[w, nrow - 3 * ncon] = d0
                    nrow += 1
    return nrow


@ti.func
def func_pgs(w, ncon, nrow, iterations, tol, maxv: ti.template(), dof_i: ti.template(), M: ti.template(),
             J: ti.template(), Y: ti.template(), row_f: ti.template(), lim_dof: ti.template(),
             vnew: ti.template()) -> int:
    """Projected Gauss-Seidel on the rows; vnew (W, 1, nv) becomes the constrained velocity.

    The velocity lives in a thread-local array (maxv >= nv entries) while the rows are swept: a
    store into an ndarray may alias every other ndarray as far as the compiler knows, so with
    vnew in an ndarray each row's J . v and v += Y dl reload everything (half the speed). The
    loops run over all maxv columns of the rows (zero past nv): with nv = 28 a loop vectorised
    32 at a time would never run its vector body.

    A row without impulse is solved (Y_r, its diagonal) only when it first needs one: most of the
    dog's contacts are speculative (inside the margin, not touching) and never do. Skipping them
    changes no number: with no impulse yet, the update is max(0 + (target - J v) / diag, 0), zero
    whatever the diagonal when target <= J v."""
    nv = dof_i.shape[0]
    ncol = J.shape[2]  # maxv, but read at run time: a loop of a constant trip count would be unrolled
    # and its loads turned into gathers; this one vectorises
    v = ti.Vector([0.0] * maxv)
    for d in range(nv):
        v[d] = vnew[w, 0, d]
    done = 0
    nlim = nrow - 3 * ncon
    # pass 0 applies the warm-start impulses (solving the rows that have one first), passes 1.. are
    # the sweeps; one loop, so that the kernel holds one copy of func_solve_rows. A pass visits the
    # contacts (three rows each) and then the joint limits (one row each) in row order
    for it in range(iterations + 1):
        change = 0.0  # the largest row-velocity change of this sweep (m/s, rad/s at limits)
        for g in range(ncon + nlim):
            lim = g >= ncon
            r = 3 * g
            if lim:
                r = 2 * ncon + g
            ln = row_f[w, r, RF_LAMBDA]
            s = 0.0
            if it > 0:
                if lim:
                    # J is +-1 at the joint's dof and zero elsewhere, so J v is that one product:
                    # the dense sum would add only zeros to it, which leaves it as it is
                    d0 = lim_dof[w, g - ncon]
                    s = J[w, r, d0] * v[d0]
                else:
                    for d in range(ncol):
                        s += J[w, r, d] * v[d]
            if row_f[w, r, RF_DIAG] == 0.0:
                # unsolved, so no impulse on any of its rows yet (bar a warm start): it stays so
                # unless J v < target. A limit row starts without impulse
                if it > 0:
                    if row_f[w, r, RF_TARGET] - s <= 0.0:
                        continue
                elif lim or (ln == 0.0 and row_f[w, r + 1, RF_LAMBDA] == 0.0 and row_f[w, r + 2, RF_LAMBDA] == 0.0):
                    continue
                func_solve_rows(w, r, 1 if lim else 3, maxv, dof_i, M, J, Y, row_f)
            if it == 0:
                for k in range(3):
                    dl = row_f[w, r + k, RF_LAMBDA]
                    if dl != 0.0:
                        for d in range(ncol):
                            v[d] = v[d] + Y[w, r + k, d] * dl
                continue
            new = ti.max(ln + (row_f[w, r, RF_TARGET] - s) * row_f[w, r, RF_INV], 0.0)
            dl = new - ln
            change = ti.max(change, ti.abs(dl) * row_f[w, r, RF_DIAG])
            for d in range(ncol):
                v[d] = v[d] + Y[w, r, d] * dl
            row_f[w, r, RF_LAMBDA] = new
            if lim:
                continue
            l1 = row_f[w, r + 1, RF_LAMBDA]
            l2 = row_f[w, r + 2, RF_LAMBDA]
            if new == 0.0 and l1 == 0.0 and l2 == 0.0:
                # a contact without normal impulse whose friction impulses are zero: its disk has
                # radius 0, so they stay zero and v is unchanged (most of the dog's speculative
                # contacts: ~4.6 of 7 per step); skip their two dot products and updates
                continue
            s1 = 0.0
            for d in range(ncol):
                s1 += J[w, r + 1, d] * v[d]
            s2 = 0.0
            for d in range(ncol):
                s2 += J[w, r + 2, d] * v[d]
            n1 = l1 - s1 * row_f[w, r + 1, RF_INV]
            n2 = l2 - s2 * row_f[w, r + 2, RF_INV]
            lim_f = row_f[w, r, RF_MU] * new
            norm = ti.sqrt(n1 * n1 + n2 * n2)
            if norm > lim_f:
                scale = lim_f / norm
                n1 *= scale
                n2 *= scale
            d1 = n1 - l1
            for d in range(ncol):
                v[d] = v[d] + Y[w, r + 1, d] * d1
            d2 = n2 - l2
            change = ti.max(change, ti.abs(d1) * row_f[w, r + 1, RF_DIAG], ti.abs(d2) * row_f[w, r + 2, RF_DIAG])
            for d in range(ncol):
                v[d] = v[d] + Y[w, r + 2, d] * d2
            row_f[w, r + 1, RF_LAMBDA] = n1
            row_f[w, r + 2, RF_LAMBDA] = n2
        if it > 0:
            done += 1
            if change <= tol:
                break
    for d in range(nv):
        vnew[w, 0, d] = v[d]
    return done


@ti.func
def func_store_warmstart(w, ncon, nprev, con_i: ti.template(), row_f: ti.template(), slot_lam: ti.template(),
                         warm_slot: ti.template()):
    """Keep this step's contact impulses per slot, for warm-starting the next step. Only the slots
    of the previous step's nprev contacts (warm_slot) can hold impulses, so only those are cleared
    (not all of the model's slots: 243 for the dog)."""
    for c in range(nprev):
        for k in ti.static(range(3)):
            slot_lam[w, warm_slot[w, c], k] = 0.0
    for c in range(ncon):
        slot = con_i[w, c, CI_SLOT]
        warm_slot[w, c] = slot
        for k in ti.static(range(3)):
            slot_lam[w, slot, k] = row_f[w, 3 * c + k, RF_LAMBDA]
