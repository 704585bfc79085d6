"""The step, as a recipe of named stages.

One fused kernel advances every world by ``nsteps`` steps: the world index is the outer
parallel loop, so each world's working set stays in cache through all stages and the launch
cost is paid once per call, not once per stage. Each stage is a ``func_*`` in ``tiphys/kernels``,
called in the order of ``stages.STEP``, the one list of the step's stages (tests/tiphys/test_stages.py
checks that both kernels call the same stages in the same order).
``lanes`` (a template) worlds go through the symplectic sweeps together (2 on the CPU, 1 on a GPU).
``opt_f`` = (h, margin, angle_margin, erp, slop, warmstart, max_speed, max_push, PGS tolerance); ``opt_i`` =
(PGS iterations, fixed-point sweeps of the symplectic step, water on). ``water`` (a template) compiles
the fluid stage in or out: it is about a fifth of the code that LLVM compiles again from Taichi's
cache in every process, which a simulator without water then does not wait for at start-up.
``maxv`` (a template: one compilation per value) sizes the thread-local arrays that hold a world's
hot vectors (velocity, constraint rows being built, tree solves): at least nv and nbody; ``maxg`` those of the geoms'
bounding spheres (at least ngeom). See Simulator.
"""

import taichi as ti

from .kernels.collision import func_detect
from .kernels.constraints import func_build_rows, func_pgs, func_store_warmstart
from .kernels.dynamics import (
    func_actuation,
    func_body_inertias,
    func_crba,
    func_gravity_forces,
    func_mass_factor,
    func_momentum,
    func_symplectic,
)
from .kernels.fluid import func_fluid, func_wet
from .kernels.integrate import func_integrate, func_new_momentum, func_velocity_ok
from .kernels.kinematics import func_kinematics

nd = ti.types.ndarray()


@ti.kernel
def kernel_step(nsteps: int, spread: int, lanes: ti.template(), maxv: ti.template(), maxg: ti.template(),
                water: ti.template(), opt_f: nd, opt_i: nd,
                body_i: nd, body_f: nd, jnt_i: nd, jnt_f: nd, dof_i: nd, dof_f: nd, geom_i: nd, geom_f: nd,
                hull: nd, pair_i: nd, act_i: nd, act_f: nd, world_f: nd, act_w: nd,
                qpos: nd, qvel: nd, mom: nd, momvalid: nd, ctrl: nd, qfrc_applied: nd, xfrc: nd, failed: nd,
                xpos: nd, xquat: nd, xmat: nd, xipos: nd, gxpos: nd, gxmat: nd, cdof: nd, cvel: nd, cfrc: nd,
                binert: nd, crb: nd, M: nd, qfrc: nd, rhs: nd, adiag: nd, vnew: nd, vaux: nd, act_force: nd,
                con_f: nd, con_i: nd, ncon_out: nd, niter: nd, J: nd, Y: nd, row_f: nd, lim_dof: nd, slot_lam: nd,
                warm_slot: nd, tri: nd, body_tri: nd, fl: nd, fluid_f: nd, xfrc_fluid: nd, subvol: nd, ncut: nd):
    h = opt_f[0]
    # Taichi's CPU backend hands out a range loop in blocks of up to 512 iterations (block_dim is
    # ignored there), so a population of a few hundred heavy worlds would run on one core. The
    # loop therefore runs over n_worlds * spread iterations, of which every spread-th does a world.
    # Since w is then not the loop index, Taichi cannot prove that a[w, ...] += x is private to
    # the iteration and would make it atomic (3x slower): the kernels write a = a + x instead.
    # Worlds go in groups of ``lanes``: the symplectic sweeps (tree walks, chains of dependent
    # arithmetic) run the group's worlds as lanes together, sharing the tree's index loads and
    # overlapping their chains; every other stage runs each world in turn. A lane computes what a
    # lone world would, in the same order: the trajectories are those of one world per iteration.
    nw = qpos.shape[0]
    for t in range(((nw + lanes - 1) // lanes) * spread):
        if t % spread == 0:
            w0 = lanes * (t // spread)
            w1 = ti.min(w0 + lanes - 1, nw - 1)  # the last group may be short
            nv = qvel.shape[1]
            for k in range(nsteps + 1):
                live = -1  # a world of the group still stepping
                for w in range(w0, w1 + 1):
                    # kinematics: body poses, dof axes, body velocities; after the last step those of
                    # the final state, for sensors and the numpy API (one loop, so that the kernel
                    # holds one copy of it: with the detection, the largest stage LLVM compiles at
                    # start-up)
                    if k == nsteps or failed[w] == 0:
                        func_kinematics(w, body_i, body_f, jnt_i, jnt_f, qpos, qvel, xpos, xquat, xmat, xipos, cdof,
                                        cvel)
                    if k < nsteps and failed[w] == 0:
                        live = w
                        # fluid: buoyancy and drag on every surface triangle (when there is water)
                        if ti.static(water):
                            if opt_i[2] != 0:
                                func_fluid(w, h, body_i, body_f, world_f, xpos, xmat, cvel, tri, body_tri, fl,
                                           fluid_f, xfrc_fluid, subvol, ncut)
                        # inertia: body and composite inertias, the momentum if unknown
                        func_body_inertias(w, body_i, body_f, world_f, xipos, xmat, binert, crb)
                        if momvalid[w] == 0:
                            func_crba(w, dof_i, dof_f, cdof, crb, M)
                            func_momentum(w, dof_i, M, qvel, mom)
                            momvalid[w] = 1
                        # forces: gravity and external, actuators and damping (implicit part into M)
                        func_gravity_forces(w, body_i, dof_i, world_f, xipos, xfrc, xfrc_fluid, cdof, binert, cfrc,
                                            qfrc, act_i, act_f, act_w, ctrl, xpos, xmat)
                        func_actuation(w, h, dof_i, dof_f, act_i, act_f, act_w, world_f, qpos, qvel, ctrl,
                                       qfrc_applied, rhs, adiag, act_force)
                        for d in range(nv):
                            rhs[w, d] = rhs[w, d] + (mom[w, d] + h * qfrc[w, d])
                        # joint-space M (CRBA) with the implicit part, factored
                        func_mass_factor(w, maxv, dof_i, dof_f, cdof, crb, adiag, M)
                if live >= 0:
                    # symplectic Euler: fixed-point sweeps for the axis-motion forces at the new
                    # velocity. The lanes of failed worlds (and past a short group's end) repeat a
                    # live world, so that those stay as they were
                    wg = [ti.min(w0 + g, w1) for g in ti.static(range(lanes))]
                    ws = [wg[g] if failed[wg[g]] == 0 else live for g in ti.static(range(lanes))]
                    func_symplectic(ws, h, opt_i[1], maxv, body_i, jnt_i, dof_i, cdof, binert, M, qvel, rhs,
                                    vnew, vaux)
                for w in range(w0, w1 + 1):
                    if k < nsteps and failed[w] == 0:
                        # contacts and joint limits: detect, build rows, projected Gauss-Seidel
                        ncon = func_detect(w, opt_f[1], maxg, pair_i, geom_i, geom_f, hull, world_f, xpos,
                                           xmat, gxpos, gxmat, con_f, con_i)
                        nrow = func_build_rows(w, ncon, h, opt_f[3], opt_f[4], opt_f[2], opt_f[5], opt_f[7], maxv,
                                               body_i, dof_i, jnt_i, jnt_f, world_f, qpos, cdof, con_f, con_i,
                                               slot_lam, J, row_f, lim_dof)
                        niter[w] = func_pgs(w, ncon, nrow, opt_i[0], opt_f[8], maxv, dof_i, M, J, Y, row_f, lim_dof,
                                            vnew)
                        func_store_warmstart(w, ncon, ncon_out[w], con_i, row_f, slot_lam, warm_slot)
                        ncon_out[w] = ncon
                        # integrate, unless this world diverged: then it is marked and frozen
                        if func_velocity_ok(w, nv, opt_f[6], vnew) == 1:
                            func_new_momentum(w, h, nrow, maxv, rhs, vaux, adiag, J, row_f, vnew, mom)
                            func_integrate(w, h, jnt_i, qpos, qvel, vnew)
                        else:
                            failed[w] = 1


@ti.kernel
def kernel_wet(body_i: nd, xpos: nd, xmat: nd, tri: nd, body_tri: nd, fluid_f: nd, wet: nd):
    """Which surface triangles are at least partly under water, for the current poses."""
    for w in range(xpos.shape[0]):
        func_wet(w, body_i, xpos, xmat, tri, body_tri, fluid_f, wet)
