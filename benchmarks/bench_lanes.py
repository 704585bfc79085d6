"""SIMD across worlds: the factorization and a tree solve one world at a time against 8 worlds as vector lanes.

The step runs one world per thread (two through the symplectic sweeps), so its arithmetic is
scalar chains; the worlds of a population share the tree, so every index and branch of a stage
that does not depend on contacts is common to them, and 8 single-precision worlds fill an AVX2
register. This measures what that is worth on two such stages. The joint-space matrix's
L^T D L factorization (``func_mass_factor``, 2.4-2.7 thread-µs per dog-step): the engine's
function per world, against the same algorithm with every quantity an 8-vector whose lanes are 8
worlds (``func_mass_factor_lanes`` below). Its inputs (the composite inertias, the dofs' motion
subspaces, the actuators' implicit damping) are gathered from the step's world-outermost arrays;
the factor goes to an array that holds each entry's 8 worlds side by side, so that it is loaded
and stored a vector at a time (with the factor gathered and scattered too it was 1.4-1.5x, not
1.6x: the layout of M is what matters). And a solve M^-1 v of a dense vector with that factor (what
each of the symplectic sweeps does, 0.7-0.8 thread-µs per dog-step), as the step does it (worlds
in pairs, ``func_tree_solve_lanes``) against 8 lanes. On the state of bench_core's walking dogs
(or ``--task``'s evaluation, as bench_stages), CPU time over all threads per world and call,
alternated ``--reps`` times. Prints JSON, with how far the results differ.

    python -m benchmarks.bench_lanes [--worlds 256] [--reps 10] [--calls 100] [--model FILE] [--task stand-up]

``--model`` defaults to the dog (``dogevo export-mjcf out/dog``). In the step (the factorization
only; eighteenth session, docs/performance.md "The factorization as vector lanes"): land
1.07-1.09x, the stand-up's lying start 1.06x; it rounds land differently and was not kept.
"""

import argparse
import json
import os
import sys
import time

import numpy as np

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import taichi as ti

    import tiphys

from tiphys.kernels.dynamics import func_mass_factor, func_tree_solve_lanes
from tiphys.layout import DF_ARMATURE, DI_ANC, DI_BODY, DI_DEPTH, DI_DESC, DI_NDESC

from .bench_ab import ROOT, alternate, speedups
from .bench_stages import task_state, walking_state

nd = ti.types.ndarray()
LANES = 8


@ti.func
def func_bi(b0, nv, i, j):
    """Index of entry (i, j) of the block of worlds b0 .. b0 + LANES - 1 (b0 a multiple of LANES) in
    a flat array that holds each entry's LANES worlds side by side."""
    return (((b0 // LANES) * nv + i) * nv + j) * LANES


@ti.func
def func_gather(a: ti.template(), ws: ti.template(), i, k):
    """Entry k of a[ws[l], i] for every lane l, as one vector."""
    return ti.Vector([a[ws[l], i][k] for l in ti.static(range(LANES))])


@ti.func
def func_mass_factor_lanes(ws: ti.template(), b0, maxv: ti.template(), dof_i: ti.template(), dof_f: ti.template(),
                           cdof: ti.template(), crb: ti.template(), adiag: ti.template(), MB: ti.template()):
    """func_mass_factor for the worlds ws (b0 .. b0 + LANES - 1) as the lanes of the same vector
    operations: the same left-looking algorithm, every per-world scalar a LANES-vector."""
    nv = dof_i.shape[0]
    piv = ti.Matrix([[0.0] * LANES for _ in range(maxv)])  # D of the rows done, per lane
    for ii in range(nv):
        i = nv - 1 - ii
        di = dof_i[i, DI_DEPTH]
        bi = dof_i[i, DI_BODY]
        I = [func_gather(crb, ws, bi, k) for k in ti.static(range(13))]
        sv = [func_gather(cdof, ws, i, k) for k in ti.static(range(6))]
        # F = I s for the packed inertia (m, h, J) of func_inertia_times: (J w + h x v, m v - h x w)
        F = [ti.Vector([0.0] * LANES) for _ in ti.static(range(6))]
        for a in ti.static(range(3)):
            b, c = ti.static((a + 1) % 3, (a + 2) % 3)
            F[a] = I[4 + 3 * a] * sv[0] + I[5 + 3 * a] * sv[1] + I[6 + 3 * a] * sv[2] + (
                I[1 + b] * sv[3 + c] - I[1 + c] * sv[3 + b])
            F[3 + a] = I[0] * sv[3 + a] - (I[1 + b] * sv[c] - I[1 + c] * sv[b])
        # d: the diagonal, r[t]: the column of the t-th ancestor (as func_mass_factor's r)
        d = sv[0] * F[0]
        for k in ti.static(range(1, 6)):
            d = d + sv[k] * F[k]
        d = d + dof_f[i, DF_ARMATURE] + ti.Vector([adiag[ws[l], i] for l in ti.static(range(LANES))])
        r = ti.Matrix([[0.0] * LANES for _ in range(maxv)])
        for t in range(di):
            an = dof_i[i, DI_ANC + t]
            x = func_gather(cdof, ws, an, 0) * F[0]
            for k in ti.static(range(1, 6)):
                x = x + func_gather(cdof, ws, an, k) * F[k]
            for l in ti.static(range(LANES)):
                r[t, l] = x[l]
        d0 = dof_i[i, DI_DESC]
        for q in range(dof_i[i, DI_NDESC]):
            k = dof_i[i, d0 + q]
            s = dof_i[k, DI_DEPTH] - di  # i is k's ancestor number s - 1, i's own follow it
            e = func_bi(b0, nv, k, i)
            lki = ti.Vector([MB[e + l] for l in ti.static(range(LANES))])
            c = lki * ti.Vector([piv[k, l] for l in ti.static(range(LANES))])
            d = d - c * lki
            for t in range(di):
                e = func_bi(b0, nv, k, dof_i[k, DI_ANC + s + t])
                for l in ti.static(range(LANES)):
                    r[t, l] = r[t, l] - c[l] * MB[e + l]
        dinv = 1.0 / d
        e = func_bi(b0, nv, i, i)
        for l in ti.static(range(LANES)):
            piv[i, l] = d[l]
            MB[e + l] = dinv[l]
        for t in range(di):
            e = func_bi(b0, nv, i, dof_i[i, DI_ANC + t])
            for l in ti.static(range(LANES)):
                MB[e + l] = r[t, l] * dinv[l]


@ti.func
def func_tree_solve_vec(b0, dof_i: ti.template(), MB: ti.template(), x: ti.template()):
    """x[:, l] <- M^-1 x[:, l] for the worlds b0 .. b0 + LANES - 1 as lanes (x a (maxv, LANES)
    local), with func_mass_factor_lanes' factor: func_tree_solve_lanes's passes without its skip of
    zero entries (the symplectic sweeps' vectors are dense)."""
    nv = dof_i.shape[0]
    for kk in range(nv):
        k = nv - 1 - kk
        for t in range(dof_i[k, DI_DEPTH]):
            i = dof_i[k, DI_ANC + t]
            e = func_bi(b0, nv, k, i)
            for l in ti.static(range(LANES)):
                x[i, l] = x[i, l] - MB[e + l] * x[k, l]
    for k in range(nv):
        e = func_bi(b0, nv, k, k)
        for l in ti.static(range(LANES)):
            x[k, l] = x[k, l] * MB[e + l]
    for k in range(nv):
        for t in range(dof_i[k, DI_DEPTH]):
            i = dof_i[k, DI_ANC + t]
            e = func_bi(b0, nv, k, i)
            for l in ti.static(range(LANES)):
                x[k, l] = x[k, l] - MB[e + l] * x[i, l]


@ti.kernel
def kernel_solve_pairs(calls: int, spread: int, maxv: ti.template(), dof_i: nd, M: nd, qvel: nd, out: nd):
    """M^-1 qvel ``calls`` times in every pair of worlds, as the step's symplectic sweeps do it."""
    nv = dof_i.shape[0]
    for t in range((qvel.shape[0] // 2) * spread):
        if t % spread == 0:
            w = (t // spread) * 2
            for _ in range(calls):
                xs = [ti.Vector([0.0] * maxv) for _ in ti.static(range(2))]
                for d in range(nv):
                    for g in ti.static(range(2)):
                        xs[g][d] = qvel[w + g, d]
                func_tree_solve_lanes((w, w + 1), dof_i, M, xs)
                for d in range(nv):
                    for g in ti.static(range(2)):
                        out[w + g, d] = xs[g][d]


@ti.kernel
def kernel_solve_lanes(calls: int, spread: int, maxv: ti.template(), dof_i: nd, MB: nd, qvel: nd, out: nd):
    """M^-1 qvel ``calls`` times in every block of LANES worlds, as lanes."""
    nv = dof_i.shape[0]
    for t in range((qvel.shape[0] // LANES) * spread):
        if t % spread == 0:
            b0 = (t // spread) * LANES
            for _ in range(calls):
                x = ti.Matrix([[0.0] * LANES for _ in range(maxv)])
                for d in range(nv):
                    for l in ti.static(range(LANES)):
                        x[d, l] = qvel[b0 + l, d]
                func_tree_solve_vec(b0, dof_i, MB, x)
                for d in range(nv):
                    for l in ti.static(range(LANES)):
                        out[b0 + l, d] = x[d, l]


@ti.kernel
def kernel_per_world(calls: int, spread: int, maxv: ti.template(), dof_i: nd, dof_f: nd, cdof: nd, crb: nd,
                     adiag: nd, M: nd):
    """The engine's factorization ``calls`` times in every world (the step's spread loop)."""
    for t in range(cdof.shape[0] * spread):
        if t % spread == 0:
            w = t // spread
            for _ in range(calls):
                func_mass_factor(w, maxv, dof_i, dof_f, cdof, crb, adiag, M)


@ti.kernel
def kernel_lanes(calls: int, spread: int, maxv: ti.template(), dof_i: nd, dof_f: nd, cdof: nd, crb: nd,
                 adiag: nd, MB: nd):
    """func_mass_factor_lanes ``calls`` times in every block of LANES worlds (n_worlds a multiple
    of LANES)."""
    for t in range((cdof.shape[0] // LANES) * spread):
        if t % spread == 0:
            b0 = (t // spread) * LANES
            ws = [b0 + l for l in ti.static(range(LANES))]
            for _ in range(calls):
                func_mass_factor_lanes(ws, b0, maxv, dof_i, dof_f, cdof, crb, adiag, MB)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=256)
    ap.add_argument("--reps", type=int, default=10)
    ap.add_argument("--calls", type=int, default=100)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--model", default=os.path.join(ROOT, "out", "dog", "dog.xml"))
    ap.add_argument("--task", help="a task's evaluation state instead (e.g. stand-up), as bench_stages")
    ap.add_argument("--population", type=int, default=64)
    a = ap.parse_args(argv)
    if not a.task and not os.path.isfile(a.model):
        sys.exit(f"bench_lanes: {a.model}: no such model file (dogevo export-mjcf out/dog writes the dog's)")
    with stdout_to_stderr():
        tiphys.init("cpu", threads=a.threads)
    if not a.task and a.worlds % LANES:
        ap.error(f"--worlds must be a multiple of {LANES}")
    sim = task_state(a.task, a.population, 50) if a.task else walking_state(a.model, a.worlds, 300)
    W = sim.n_worlds
    if W % LANES:  # a task's conditions times the population
        sys.exit(f"bench_lanes: {a.task}'s evaluation has {W} worlds, not a multiple of {LANES}: "
                 "choose another --population")
    m, s = sim._m, sim._s
    nv = s["cdof"].shape[1]
    MB = ti.ndarray(sim.real, (W * nv * nv,))
    common = (sim._maxv, m["dof_i"], m["dof_f"], s["cdof"], s["crb"], s["adiag"])
    spread_lanes = tiphys.backend.world_spread(W // LANES)
    kernel_per_world(1, sim._spread, *common, s["M"])
    kernel_lanes(1, spread_lanes, *common, MB)
    ti.sync()
    one = s["M"].to_numpy().reshape(W, nv, nv)
    lanes = MB.to_numpy().reshape(W // LANES, nv, nv, LANES).transpose(0, 3, 1, 2).reshape(W, nv, nv)
    nz = one != 0
    # per world, relative to the factor's largest entry (entries near zero differ more relatively)
    rel = np.abs(one - lanes).max(axis=(1, 2)) / np.abs(one).max(axis=(1, 2))

    spread_pairs = tiphys.backend.world_spread(W // 2)
    vel = (sim._maxv, m["dof_i"])
    out1, out8 = ti.ndarray(sim.real, (W, nv)), ti.ndarray(sim.real, (W, nv))
    kernel_solve_pairs(1, spread_pairs, *vel, s["M"], s["qvel"], out1)
    kernel_solve_lanes(1, spread_lanes, *vel, MB, s["qvel"], out8)
    ti.sync()
    x1, x8 = out1.to_numpy(), out8.to_numpy()
    xrel = np.abs(x1 - x8).max(axis=1) / np.abs(x1).max(axis=1)

    def timed(kernel, args):
        def run():
            ti.sync()
            c0 = time.process_time()
            kernel(a.calls, *args)
            ti.sync()
            return (time.process_time() - c0) / (W * a.calls) * 1e6
        return run

    def report(o, n):
        return {"one_world_us": {"best": round(float(o.min()), 3), "median": round(float(np.median(o)), 3)},
                "lanes_us": {"best": round(float(n.min()), 3), "median": round(float(np.median(n)), 3)},
                **speedups(o, n)}

    fo, fn = alternate({"per world": timed(kernel_per_world, (sim._spread, *common, s["M"])),
                        "lanes": timed(kernel_lanes, (spread_lanes, *common, MB))}, a.reps)
    so, sn = alternate({"pairs": timed(kernel_solve_pairs, (spread_pairs, *vel, s["M"], s["qvel"], out1)),
                        "lanes": timed(kernel_solve_lanes, (spread_lanes, *vel, MB, s["qvel"], out8))}, a.reps)
    print(json.dumps({"benchmark": "the factorization and a tree solve one world at a time and as 8 vector lanes",
                      "model": a.task or a.model, "n_worlds": W, "threads": a.threads, "lanes": LANES,
                      "unit": "thread-µs per world and call",
                      "factorization": {**report(fo, fn),
                                        "max_difference_relative_to_largest_entry": float(rel.max()),
                                        "entries_bit_equal": round(float(np.mean(one[nz] == lanes[nz])), 3)},
                      "tree_solve (against worlds in pairs, as the sweeps)": {
                          **report(so, sn), "max_difference_relative_to_largest_entry": float(xrel.max())}},
                     indent=1))


if __name__ == "__main__":
    main()
