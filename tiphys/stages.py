"""The step as one kernel per stage, for devices that bind few arrays to a kernel.

Taichi's Vulkan backend binds every ndarray argument of a kernel as a storage buffer of its own
and does not check the device's limit (``maxPerStageDescriptorStorageBuffers``): past it a kernel
silently leaves arrays unwritten or crashes the driver (tiphys/runtime/vulkan_caps.py). The fused
``pipeline.kernel_step`` takes 59 arrays; Mesa's llvmpipe binds 32, MoltenVK 31. Here each stage
is a kernel of its own over the worlds (one iteration per world), taking only the arrays it reads
or writes: at most 20 (backend.step_buffers). The stages are the same ``func_*`` in the same order
as in the fused kernel, and what one stage hands the next inside the fused kernel as a local (a
world's contact and row counts) goes through ``stage_i`` (W, 2) here, so the arithmetic is the
fused kernel's (tests/tiphys/test_stages.py compares them). A step costs ten launches, where the
fused kernel takes any number of steps in one: a GPU pays that in microseconds, the CPU backend in
far more, so it keeps the fused kernel (Simulator: ``stages=None``).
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
from .kernels.fluid import func_fluid
from .kernels.integrate import func_integrate, func_new_momentum, func_velocity_ok
from .kernels.kinematics import func_kinematics
from .runtime.launch import ndarray_parameters

nd = ti.types.ndarray()


def world_class(n_worlds: int) -> int:
    """How many iterations the stage kernels' world loop runs (a template: one compilation per
    class): n_worlds rounded up to a power of two from 64, the extra iterations returning at once.
    Taichi's SPIR-V code runs a loop whose end is known only at the launch as a grid of 65,536
    invocations striding over it (kMaxNumThreadsGridStrideLoop): on llvmpipe the kinematics of 8
    worlds took 23.4 ms that way, and 0.59 ms with the end a template."""
    size = 64
    while size < n_worlds:
        size *= 2
    return size


@ti.kernel
def kernel_stage_kinematics(final: int, nwc: ti.template(), body_i: nd, body_f: nd, jnt_i: nd, jnt_f: nd, qpos: nd,
                            qvel: nd, xpos: nd, xquat: nd, xmat: nd, xipos: nd, cdof: nd, cvel: nd, failed: nd):
    """kinematics: body poses, dof axes, body velocities (of every world when ``final``)."""
    for w in range(nwc):
        if w >= failed.shape[0]:
            continue  # past the population: see world_class
        if final != 0 or failed[w] == 0:
            func_kinematics(w, body_i, body_f, jnt_i, jnt_f, qpos, qvel, xpos, xquat, xmat, xipos, cdof, cvel)


@ti.kernel
def kernel_stage_fluid(nwc: ti.template(), opt_f: nd, opt_i: nd, body_i: nd, body_f: nd, world_f: nd, xpos: nd,
                       xmat: nd, cvel: nd, tri: nd, body_tri: nd, fl: nd, fluid_f: nd, xfrc_fluid: nd, subvol: nd,
                       ncut: nd, failed: nd):
    """fluid: buoyancy and drag on every surface triangle (when there is water)."""
    for w in range(nwc):
        if w >= failed.shape[0]:
            continue  # past the population: see world_class
        if failed[w] == 0 and opt_i[2] != 0:
            func_fluid(w, opt_f[0], body_i, body_f, world_f, xpos, xmat, cvel, tri, body_tri, fl, fluid_f,
                       xfrc_fluid, subvol, ncut)


@ti.kernel
def kernel_stage_inertia(nwc: ti.template(), body_i: nd, body_f: nd, world_f: nd, xipos: nd, xmat: nd, binert: nd,
                         crb: nd, momvalid: nd, dof_i: nd, dof_f: nd, cdof: nd, M: nd, qvel: nd, mom: nd, failed: nd):
    """inertia: body and composite inertias, the momentum if unknown."""
    for w in range(nwc):
        if w >= failed.shape[0]:
            continue  # past the population: see world_class
        if failed[w] == 0:
            func_body_inertias(w, body_i, body_f, world_f, xipos, xmat, binert, crb)
            if momvalid[w] == 0:
                func_crba(w, dof_i, dof_f, cdof, crb, M)
                func_momentum(w, dof_i, M, qvel, mom)
                momvalid[w] = 1


@ti.kernel
def kernel_stage_gravity(nwc: ti.template(), body_i: nd, dof_i: nd, world_f: nd, xipos: nd, xfrc: nd, xfrc_fluid: nd,
                         cdof: nd, binert: nd, cfrc: nd, qfrc: nd, act_i: nd, act_f: nd, act_w: nd, ctrl: nd, xpos: nd,
                         xmat: nd, failed: nd):
    """forces: gravity, applied, fluid and thrust body forces."""
    for w in range(nwc):
        if w >= failed.shape[0]:
            continue  # past the population: see world_class
        if failed[w] == 0:
            func_gravity_forces(w, body_i, dof_i, world_f, xipos, xfrc, xfrc_fluid, cdof, binert, cfrc, qfrc, act_i,
                                act_f, act_w, ctrl, xpos, xmat)


@ti.kernel
def kernel_stage_actuation(nwc: ti.template(), maxv: ti.template(), opt_f: nd, dof_i: nd, dof_f: nd, act_i: nd,
                           act_f: nd, act_w: nd, world_f: nd, qpos: nd, qvel: nd, ctrl: nd, qfrc_applied: nd, rhs: nd,
                           adiag: nd, act_force: nd, mom: nd, qfrc: nd, cdof: nd, crb: nd, M: nd, failed: nd):
    """forces: actuators and damping (the implicit part into M), then M factored."""
    for w in range(nwc):
        if w >= failed.shape[0]:
            continue  # past the population: see world_class
        if failed[w] == 0:
            h = opt_f[0]
            func_actuation(w, h, dof_i, dof_f, act_i, act_f, act_w, world_f, qpos, qvel, ctrl, qfrc_applied, rhs,
                           adiag, act_force)
            for d in range(qvel.shape[1]):
                rhs[w, d] = rhs[w, d] + (mom[w, d] + h * qfrc[w, d])
            func_mass_factor(w, maxv, dof_i, dof_f, cdof, crb, adiag, M)


@ti.kernel
def kernel_stage_symplectic(nwc: ti.template(), maxv: ti.template(), opt_f: nd, opt_i: nd, body_i: nd, jnt_i: nd,
                            dof_i: nd, cdof: nd, binert: nd, M: nd, qvel: nd, rhs: nd, vnew: nd, vaux: nd, failed: nd):
    """symplectic Euler: fixed-point sweeps for the axis-motion forces at the new velocity."""
    for w in range(nwc):
        if w >= failed.shape[0]:
            continue  # past the population: see world_class
        if failed[w] == 0:
            func_symplectic([w], opt_f[0], opt_i[1], maxv, body_i, jnt_i, dof_i, cdof, binert, M, qvel, rhs, vnew,
                            vaux)


@ti.kernel
def kernel_stage_detect(nwc: ti.template(), maxg: ti.template(), opt_f: nd, pair_i: nd, geom_i: nd, geom_f: nd,
                        hull: nd, world_f: nd, xpos: nd, xmat: nd, gxpos: nd, gxmat: nd, con_f: nd, con_i: nd,
                        stage_i: nd, failed: nd):
    """contacts: the active contacts of each world (their count into stage_i[w, 0])."""
    for w in range(nwc):
        if w >= failed.shape[0]:
            continue  # past the population: see world_class
        if failed[w] == 0:
            stage_i[w, 0] = func_detect(w, opt_f[1], maxg, pair_i, geom_i, geom_f, hull, world_f, xpos, xmat, gxpos,
                                        gxmat, con_f, con_i)


@ti.kernel
def kernel_stage_rows(nwc: ti.template(), maxv: ti.template(), opt_f: nd, body_i: nd, dof_i: nd, jnt_i: nd, jnt_f: nd,
                      world_f: nd, qpos: nd, cdof: nd, con_f: nd, con_i: nd, slot_lam: nd, J: nd, row_f: nd,
                      lim_dof: nd, stage_i: nd, failed: nd):
    """contacts and joint limits: their constraint rows (the count into stage_i[w, 1])."""
    for w in range(nwc):
        if w >= failed.shape[0]:
            continue  # past the population: see world_class
        if failed[w] == 0:
            stage_i[w, 1] = func_build_rows(w, stage_i[w, 0], opt_f[0], opt_f[3], opt_f[4], opt_f[2], opt_f[5],
                                            opt_f[7], maxv, body_i, dof_i, jnt_i, jnt_f, world_f, qpos, cdof,
                                            con_f, con_i, slot_lam, J, row_f, lim_dof)


@ti.kernel
def kernel_stage_pgs(nwc: ti.template(), maxv: ti.template(), opt_f: nd, opt_i: nd, dof_i: nd, M: nd, J: nd, Y: nd,
                     row_f: nd, lim_dof: nd, vnew: nd, niter: nd, stage_i: nd, failed: nd):
    """projected Gauss-Seidel on the rows."""
    for w in range(nwc):
        if w >= failed.shape[0]:
            continue  # past the population: see world_class
        if failed[w] == 0:
            niter[w] = func_pgs(w, stage_i[w, 0], stage_i[w, 1], opt_i[0], opt_f[8], maxv, dof_i, M, J, Y, row_f,
                                lim_dof, vnew)


@ti.kernel
def kernel_stage_integrate(nwc: ti.template(), maxv: ti.template(), opt_f: nd, con_i: nd, row_f: nd, slot_lam: nd,
                           warm_slot: nd, ncon: nd, rhs: nd, vaux: nd, adiag: nd, J: nd, vnew: nd, mom: nd, jnt_i: nd,
                           qpos: nd, qvel: nd, stage_i: nd, failed: nd):
    """warm starts kept; integrate, unless this world diverged: then it is marked and frozen."""
    for w in range(nwc):
        if w >= failed.shape[0]:
            continue  # past the population: see world_class
        if failed[w] == 0:
            n_con, h = stage_i[w, 0], opt_f[0]
            func_store_warmstart(w, n_con, ncon[w], con_i, row_f, slot_lam, warm_slot)
            ncon[w] = n_con
            if func_velocity_ok(w, qvel.shape[1], opt_f[6], vnew) == 1:
                func_new_momentum(w, h, stage_i[w, 1], maxv, rhs, vaux, adiag, J, row_f, vnew, mom)
                func_integrate(w, h, jnt_i, qpos, qvel, vnew)
            else:
                failed[w] = 1


# A step runs these in order; the state after the last step gets kernel_stage_kinematics with
# final = 1. The Simulator binds each kernel's arguments by their names (its arrays, maxv, maxg).
STEP = (kernel_stage_kinematics, kernel_stage_fluid, kernel_stage_inertia, kernel_stage_gravity,
        kernel_stage_actuation, kernel_stage_symplectic, kernel_stage_detect, kernel_stage_rows, kernel_stage_pgs,
        kernel_stage_integrate)


def buffers(kernel) -> int:
    """How many ndarrays ``kernel`` takes: the storage buffers Taichi binds to it on Vulkan."""
    return ndarray_parameters(kernel)
