"""The step, as a recipe of named stages.

One fused kernel advances every world by ``nsteps`` steps: the world index is the outer
parallel loop, so each world's working set stays in cache through all stages and the per-step
launch cost is paid once per call, not once per stage. Each stage is a ``func_*`` in
``tiphys/kernels``.
"""

import taichi as ti

from .kernels.collision import func_detect
from .kernels.constraints import func_build_rows, func_pgs, func_store_warmstart
from .kernels.dynamics import func_actuation, func_crba, func_factor, func_rnea_bias, func_unconstrained_velocity
from .kernels.integrate import func_integrate, func_velocity_ok
from .kernels.kinematics import func_kinematics

nd = ti.types.ndarray()


@ti.kernel
def kernel_step(nsteps: int, h: float, margin: float, ang_margin: float, erp: float, slop: float,
                warm: float, iterations: int, max_speed: float,
                body_i: nd, body_f: nd, jnt_i: nd, jnt_f: nd, dof_i: nd, dof_f: nd, geom_i: nd, geom_f: nd,
                hull: nd, pair_i: nd, act_i: nd, act_f: nd, world_f: nd, act_w: nd,
                qpos: nd, qvel: nd, ctrl: nd, qfrc_applied: nd, xfrc: nd, failed: nd,
                xpos: nd, xquat: nd, xmat: nd, xipos: nd, cdof: nd, cdofdot: nd, cvel: nd, cacc: nd, cfrc: nd,
                crb_m: nd, crb_h: nd, crb_J: nd, M: nd, qfrc: nd, vnew: nd, act_force: nd,
                con_f: nd, con_i: nd, ncon_out: nd, J: nd, Y: nd, row_f: nd, lim_dof: nd, slot_lam: nd):
    for w in range(qpos.shape[0]):
        for _ in range(nsteps):
            if failed[w] == 0:
                # kinematics: body poses, dof axes and body velocities
                func_kinematics(w, body_i, body_f, jnt_i, jnt_f, qpos, qvel, xpos, xquat, xmat, xipos,
                                cdof, cdofdot, cvel)
                # forces: gravity, Coriolis and external forces (RNEA), then the inertia (CRBA)
                func_rnea_bias(w, body_i, body_f, dof_i, world_f, qvel, xipos, xmat, xfrc, cdof, cdofdot,
                               cvel, cacc, cfrc, crb_m, crb_h, crb_J, qfrc)
                func_crba(w, body_i, dof_i, dof_f, cdof, crb_m, crb_h, crb_J, M)
                # actuators and damping, implicit in M; factor and take the unconstrained step
                func_actuation(w, h, dof_i, dof_f, act_i, act_f, act_w, world_f, qpos, qvel, ctrl,
                               qfrc_applied, qfrc, M, act_force)
                func_factor(w, dof_i, M)
                func_unconstrained_velocity(w, h, dof_i, qvel, qfrc, M, vnew)
                # contacts and joint limits: detect, build rows, solve by projected Gauss-Seidel
                ncon = func_detect(w, margin, con_f.shape[1], pair_i, geom_i, geom_f, hull, world_f, xpos,
                                   xmat, con_f, con_i)
                nrow = func_build_rows(w, ncon, h, erp, slop, ang_margin, warm, body_i, dof_i, jnt_i, jnt_f,
                                       world_f, qpos, cdof, M, con_f, con_i, slot_lam, J, Y, row_f, lim_dof)
                func_pgs(w, ncon, nrow, iterations, dof_i, J, Y, row_f, vnew)
                func_store_warmstart(w, ncon, con_i, row_f, slot_lam)
                ncon_out[w] = ncon
                # integrate, unless this world diverged: then it is marked and frozen
                if func_velocity_ok(w, qvel.shape[1], max_speed, vnew) == 1:
                    func_integrate(w, h, jnt_i, qpos, qvel, vnew)
                else:
                    failed[w] = 1


@ti.kernel
def kernel_forward(body_i: nd, body_f: nd, jnt_i: nd, jnt_f: nd, qpos: nd, qvel: nd, xpos: nd, xquat: nd,
                   xmat: nd, xipos: nd, cdof: nd, cdofdot: nd, cvel: nd):
    """Kinematics only: body poses and velocities for the current qpos, qvel."""
    for w in range(qpos.shape[0]):
        func_kinematics(w, body_i, body_f, jnt_i, jnt_f, qpos, qvel, xpos, xquat, xmat, xipos,
                        cdof, cdofdot, cvel)
