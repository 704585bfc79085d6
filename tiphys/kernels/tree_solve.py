"""Solves with the joint-space mass matrix of one world, factored along the tree as L^T D L by
``dynamics.func_mass_factor`` (Featherstone, RBDA Table 6.3): one vector, several worlds' as
lanes, or three vectors at once (a contact's rows).
"""

import taichi as ti

from ..layout import DI_ANC, DI_DEPTH


@ti.func
def func_mi(w, nv, i, j):
    """Index of entry (i, j) of world w's nv x nv joint-space matrix in the flat M (W * nv * nv,).
    M is flat so that an access computes its address from the loop's own integers: a 3-D
    ndarray's address needs its shape, which the compiler reloads from the launch context after
    every store (to any array, local ones with a run-time index included), and the tree solves
    store in their inner loops (1.2x faster flat, the same numbers)."""
    return (w * nv + i) * nv + j


@ti.func
def func_tree_solve(w, dof_i: ti.template(), M: ti.template(), x):
    """M^-1 x for a thread-local vector x (at least nv entries) of world w: func_tree_solve_lanes
    with one lane."""
    xs = func_tree_solve_lanes((w,), dof_i, M, [x])
    return xs[0]


@ti.func
def func_tree_solve_lanes(ws: ti.template(), dof_i: ti.template(), M: ti.template(), xs: ti.template()):
    """xs[l] <- M^-1 xs[l] in place for thread-local vectors of worlds ws[l] (at least nv entries),
    with the factor from func_mass_factor; returns xs. A constraint row's x is zero off the
    dofs between its bodies and the root; the first pass skips a dof where every lane's entry is
    zero (subtracting M * 0 leaves a value as it was), so a row costs its path, not the whole tree.
    Lanes walk the tree together: its index loads are shared and their dependent updates overlap."""
    nl = ti.static(len(ws))
    nv = dof_i.shape[0]
    for kk in range(nv):
        k = nv - 1 - kk
        xk = [xs[l][k] for l in ti.static(range(nl))]
        nz = xk[0] != 0.0
        for l in ti.static(range(1, nl)):
            nz = nz or xk[l] != 0.0
        if nz:
            for t in range(dof_i[k, DI_DEPTH]):
                i = dof_i[k, DI_ANC + t]
                for l in ti.static(range(nl)):
                    xs[l][i] = xs[l][i] - M[func_mi(ws[l], nv, k, i)] * xk[l]
    for k in range(nv):
        for l in ti.static(range(nl)):
            xs[l][k] = xs[l][k] * M[func_mi(ws[l], nv, k, k)]  # D^-1 (func_mass_factor)
    for k in range(nv):
        for t in range(dof_i[k, DI_DEPTH]):
            i = dof_i[k, DI_ANC + t]
            for l in ti.static(range(nl)):
                xs[l][k] = xs[l][k] - M[func_mi(ws[l], nv, k, i)] * xs[l][i]
    return xs


@ti.func
def func_tree_solve3(w, dof_i: ti.template(), M: ti.template(), x0, x1, x2):
    """func_tree_solve for three vectors at once (a contact's normal and friction rows share
    their nonzero dofs): one walk of the tree, whose chain of dependent parent lookups costs more
    than the arithmetic, for three independent updates. Each vector gets the operations of
    func_tree_solve in the same order (the first pass now also subtracts M * 0 from a vector
    whose entry is zero when another's is not, which leaves it as it was)."""
    nv = dof_i.shape[0]
    for kk in range(nv):
        k = nv - 1 - kk
        a0, a1, a2 = x0[k], x1[k], x2[k]
        if a0 != 0.0 or a1 != 0.0 or a2 != 0.0:
            for t in range(dof_i[k, DI_DEPTH]):
                i = dof_i[k, DI_ANC + t]
                m = M[func_mi(w, nv, k, i)]
                x0[i] = x0[i] - m * a0
                x1[i] = x1[i] - m * a1
                x2[i] = x2[i] - m * a2
    for k in range(nv):
        m = M[func_mi(w, nv, k, k)]  # D^-1 (func_mass_factor)
        x0[k] = x0[k] * m
        x1[k] = x1[k] * m
        x2[k] = x2[k] * m
    for k in range(nv):
        for t in range(dof_i[k, DI_DEPTH]):
            i = dof_i[k, DI_ANC + t]
            m = M[func_mi(w, nv, k, i)]
            x0[k] = x0[k] - m * x0[i]
            x1[k] = x1[k] - m * x1[i]
            x2[k] = x2[k] - m * x2[i]
    return x0, x1, x2


@ti.func
def func_solve(w, r, maxv: ti.template(), dof_i: ti.template(), M: ti.template(), xs: ti.template()):
    """xs[w, r, :] <- M^-1 xs[w, r, :], solved in a thread-local copy (the ndarray would be
    reloaded after every store, since it may alias M as far as the compiler knows)."""
    nv = dof_i.shape[0]
    x = ti.Vector([0.0] * maxv)
    for d in range(nv):
        x[d] = xs[w, r, d]
    x = func_tree_solve(w, dof_i, M, x)
    for d in range(nv):
        xs[w, r, d] = x[d]
