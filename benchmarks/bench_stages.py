"""Cost of each stage of a land step, measured one stage at a time on a representative state.

The report's dog (or ``--model``) is stepped with bench_core's open-loop controls for a while
(the dog's 10 PGS iterations), then one kernel repeats a single stage ``--reps`` times in every
world on that frozen state. A stage's cost is its CPU time (all threads together, which leaves
out the time a shared machine's neighbours take) per world and repetition, less that of the same
kernel with no stage: thread-microseconds per dog-step.
Stages that change their inputs are timed together with the stage that restores them (PGS with
building the rows, the fused CRBA and factorization reported whole). PGS starts there
from the state's own velocity, already constrained, so it stops after few sweeps: its figure is a
lower bound (the whole step with 1 against 10 PGS iterations gives the step's). The rows and detection
are understated too: the frozen state's warm starts are converged and the same branches repeat.
Writing a stage twice inside the real step is the better measure of those (rows measured 2.7
against 1.2 here, detection 2.8 against 2.2). Prints JSON.

    python -m benchmarks.bench_stages [--worlds 256] [--reps 40] [--repeat 3] [--model FILE]
    python -m benchmarks.bench_stages --task stand-up [--periods 50] [--population 64]

``--task``: instead, the state of that task's evaluation (its training conditions, the first
population of ``dogevo evolve TASK``) after ``--periods`` control periods: where an evolution's
step time goes. A stand-up population lies on the ground: about 10 contacts per dog (3-4 of them
with an impulse), against the walking scene's 4 (1), and its rows and PGS cost 7.4 thread-µs per
dog-step against 2.7.
"""

import argparse
import json
import time

import numpy as np
import taichi as ti

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import tiphys

from tiphys.kernels.collision import func_detect, func_geom_pose
from tiphys.kernels.constraints import func_build_rows, func_pgs
from tiphys.kernels.dynamics import (
    func_actuation,
    func_axis_forces,
    func_body_inertias,
    func_crba,
    func_gravity_forces,
    func_mass_factor,
)
from tiphys.kernels.kinematics import func_kinematics
from tiphys.kernels.tree_solve import func_solve

from .bench_core import DEFAULT_MODEL, controls

nd = ti.types.ndarray()

STAGES = ("none", "kinematics", "geom poses", "detect (with geom poses)", "body inertias", "crba",
          "crba + factor (fused)", "rows", "rows + pgs", "axis forces", "tree solve", "gravity + actuation")


@ti.kernel
def kernel_stage(stage: int, reps: int, spread: int, maxv: ti.template(), maxg: ti.template(), opt_f: nd, opt_i: nd,
                 body_i: nd, body_f: nd, jnt_i: nd, jnt_f: nd, dof_i: nd, dof_f: nd, geom_i: nd, geom_f: nd,
                 hull: nd, pair_i: nd, act_i: nd, act_f: nd, world_f: nd, act_w: nd,
                 qpos: nd, qvel: nd, ctrl: nd, qfrc_applied: nd, xfrc: nd,
                 xpos: nd, xquat: nd, xmat: nd, xipos: nd, gxpos: nd, gxmat: nd, cdof: nd, cvel: nd,
                 cfrc: nd, binert: nd, crb: nd, M: nd, qfrc: nd, rhs: nd, adiag: nd, vnew: nd, vaux: nd,
                 act_force: nd, con_f: nd, con_i: nd, ncon_out: nd, J: nd, Y: nd, row_f: nd, lim_dof: nd,
                 slot_lam: nd, xfrc_fluid: nd):
    """Stage ``stage`` (an index into STAGES) ``reps`` times in every world (see kernel_step for
    the spread loop)."""
    h = opt_f[0]
    for t in range(qpos.shape[0] * spread):
        if t % spread == 0:
            w = t // spread
            ncon = ncon_out[w]
            for _ in range(reps):
                if stage == 1:
                    func_kinematics(w, body_i, body_f, jnt_i, jnt_f, qpos, qvel, xpos, xquat, xmat, xipos, cdof,
                                    cvel)
                elif stage == 2:
                    for g in range(geom_i.shape[0]):
                        func_geom_pose(w, g, geom_i, geom_f, xpos, xmat, gxpos, gxmat)
                elif stage == 3:
                    ncon = func_detect(w, opt_f[1], maxg, pair_i, geom_i, geom_f, hull, world_f, xpos,
                                       xmat, gxpos, gxmat, con_f, con_i)
                elif stage == 4:
                    func_body_inertias(w, body_i, body_f, world_f, xipos, xmat, binert, crb)
                elif stage == 5:
                    func_crba(w, dof_i, dof_f, cdof, crb, M)
                elif stage == 6:
                    func_mass_factor(w, maxv, dof_i, dof_f, cdof, crb, adiag, M)
                elif stage == 7 or stage == 8:
                    nrow = func_build_rows(w, ncon, h, opt_f[3], opt_f[4], opt_f[2], opt_f[5], opt_f[7], maxv,
                                           body_i, dof_i, jnt_i, jnt_f, world_f, qpos, cdof, con_f, con_i,
                                           slot_lam, J, row_f, lim_dof)
                    if stage == 8:
                        for d in range(qvel.shape[1]):
                            vnew[w, 0, d] = qvel[w, d]
                        func_pgs(w, ncon, nrow, opt_i[0], opt_f[8], maxv, dof_i, M, J, Y, row_f, lim_dof, vnew)
                elif stage == 9:
                    x = ti.Vector([0.0] * maxv)
                    for d in range(qvel.shape[1]):
                        x[d] = qvel[w, d]
                    q = func_axis_forces(w, maxv, body_i, jnt_i, dof_i, cdof, binert, x)
                    for d in range(qvel.shape[1]):
                        vaux[w, 0, d] = q[d]
                elif stage == 10:
                    for d in range(qvel.shape[1]):
                        vaux[w, 0, d] = qvel[w, d]
                    func_solve(w, 0, maxv, dof_i, M, vaux)
                elif stage == 11:
                    func_gravity_forces(w, body_i, dof_i, world_f, xipos, xfrc, xfrc_fluid, cdof, binert, cfrc,
                                        qfrc)
                    func_actuation(w, h, dof_i, dof_f, act_i, act_f, act_w, world_f, qpos, qvel, ctrl,
                                   qfrc_applied, rhs, adiag, act_force)
            ncon_out[w] = ncon


def simulator(path, n_worlds):
    """A Simulator of ``n_worlds`` of the model at ``path`` with the dog's 10 PGS iterations."""
    with stdout_to_stderr():
        model = tiphys.load_mjcf(path)
    return tiphys.Simulator(model, n_worlds, iterations=10)


def walking_state(path, n_worlds, steps, posture=None):
    """A Simulator of ``n_worlds`` of the model at ``path`` after ``steps`` of bench_core's controls
    (from ``posture`` of dog/postures.py if given)."""
    sim = simulator(path, n_worlds)
    model = sim.model
    if posture:
        from dog.postures import posture_qpos

        sim.set_qpos(np.tile(posture_qpos(model, posture), (n_worlds, 1)))
    u = controls(model, n_worlds, steps, model.timestep)
    for k in range(0, steps, 10):
        sim.set_ctrl(u[:, k])
        sim.step(10)
    return sim


def task_state(task, population, periods):
    """The Simulator of a task's evaluation ``periods`` control periods into its episode, for the
    first population of ``dogevo evolve TASK`` with the defaults and that population size."""
    from evolution.config import load_config
    from evolution.evaluate import build_evaluator
    from evolution.run import make_optimizer_for

    cfg = load_config(None, task=task, population=population)
    ev = build_evaluator(cfg, population)
    genomes = make_optimizer_for(cfg, ev.spec.genome_length).ask()
    ev.n_control = periods  # the episode's first periods only
    ev.run(genomes)
    return ev.worlds.sim


def stage_args(sim):
    """kernel_stage's arguments after ``stage`` and ``reps``: sim's model and state arrays."""
    m, s = sim.all_arrays()
    return (sim._spread, sim._maxv, sim._maxg, sim._opt_f, sim._opt_i, m["body_i"], m["body_f"], m["jnt_i"],
            m["jnt_f"], m["dof_i"], m["dof_f"], m["geom_i"], m["geom_f"], m["hull"], m["pair_i"], m["act_i"],
            m["act_f"], s["world_f"], s["act_w"], s["qpos"], s["qvel"], s["ctrl"], s["qfrc_applied"], s["xfrc"],
            s["xpos"], s["xquat"], s["xmat"], s["xipos"], s["gxpos"], s["gxmat"], s["cdof"], s["cvel"], s["cfrc"],
            s["binert"], s["crb"], s["M"], s["qfrc"], s["rhs"], s["adiag"], s["vnew"], s["vaux"], s["act_force"],
            s["con_f"], s["con_i"], s["ncon"], s["J"], s["Y"], s["row_f"], s["lim_dof"], s["slot_lam"],
            s["xfrc_fluid"])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=256)
    ap.add_argument("--reps", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--warmup-steps", type=int, default=300)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--model", default=DEFAULT_MODEL)
    ap.add_argument("--task", help="a task's evaluation state instead (e.g. stand-up)")
    ap.add_argument("--periods", type=int, default=50, help="control periods of the task's episode first")
    ap.add_argument("--population", type=int, default=64)
    a = ap.parse_args(argv)
    with stdout_to_stderr():
        tiphys.init("cpu", threads=a.threads)
    sim = task_state(a.task, a.population, a.periods) if a.task else walking_state(a.model, a.worlds, a.warmup_steps)
    W = sim.n_worlds
    # the state after a step: M holds the factor of the last step, the rows and contacts its own
    args = stage_args(sim)
    cost = {name: float("inf") for name in STAGES}
    for _ in range(a.repeat):
        for i, name in enumerate(STAGES):
            kernel_stage(i, 1, *args)  # compile, and settle the state the stage leaves
            ti.sync()
            c0 = time.process_time()
            kernel_stage(i, a.reps, *args)
            ti.sync()
            cost[name] = min(cost[name], (time.process_time() - c0) / (W * a.reps) * 1e6)
    base = cost["none"]
    us = {k: round(v - base, 2) for k, v in cost.items() if k != "none"}
    us["pgs (rows + pgs less rows)"] = round(us["rows + pgs"] - us["rows"], 2)
    print(json.dumps({"benchmark": "cost of each stage of a land step", "model": a.task or a.model, "n_worlds": W,
                      "threads": a.threads, "mean_contacts": float(sim._get("ncon").mean()),
                      "baseline_us": round(base, 3), "thread_us_per_dog_step": us}, indent=1))


if __name__ == "__main__":
    main()
