"""The fluid stage alone, on a swimming population's state: what one call of func_fluid costs.

Runs the shipped ``swim`` behaviour (64 genomes, each perturbed by N(0, 0.02), on the task's two
training headings: 128 worlds) for ``--episode`` seconds so that the dogs are swimming, then times
a kernel that calls only the fluid stage (buoyancy and drag on every surface triangle, as in the
step) ``--repeat`` times per world, against a whole evaluation (step, controller, fitness) of the
same worlds. Prints JSON: CPU µs per world-call of the fluid stage, CPU µs per dog-step of the
evaluation, the fluid's share and triangles/s on all threads.

    python -m benchmarks.bench_fluid [--genomes 64] [--episode 1.0] [--repeat 50] [--threads 2]
    python -m benchmarks.bench_fluid --scene float [--model out/dog/dog.xml]

``--scene float``: instead, bench_water's scene (256 dogs floating at level 0.2 after 300 steps
of bench_core's controls, four bodies of each crossing the surface): the fluid stage alone on that
state, and the water step's CPU time with the fluid stage and without it (switched off for 200
steps in the same run).
"""

import argparse
import json
import os
import time
from dataclasses import replace

import numpy as np

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import taichi as ti

    import tiphys

from tiphys.kernels.fluid import func_fluid

nd = ti.types.ndarray()
SHIPPED = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "evolution", "behaviours")


def fluid_kernel(func_fluid):
    """A kernel calling ``func_fluid`` (the step's fluid stage) ``reps`` times per world, with the
    step's world spread."""

    @ti.kernel
    def kernel(reps: int, spread: int, h: float, body_i: nd, body_f: nd, world_f: nd, xpos: nd, xmat: nd,
               cvel: nd, tri: nd, body_tri: nd, fl: nd, fluid_f: nd, xfrc_fluid: nd, subvol: nd, ncut: nd):
        for i in range(xpos.shape[0] * spread):
            if i % spread == 0:
                w = i // spread
                for _ in range(reps):
                    func_fluid(w, h, body_i, body_f, world_f, xpos, xmat, cvel, tri, body_tri, fl, fluid_f,
                               xfrc_fluid, subvol, ncut)

    return kernel


kernel_fluid_only = fluid_kernel(func_fluid)


def fluid_timer(sim):
    """A function of reps: CPU seconds of ``reps`` calls of the fluid stage on every world of sim."""
    m, s = sim.all_arrays()

    def run(reps):
        c0 = time.process_time()
        kernel_fluid_only(reps, sim._spread, sim.timestep, m["body_i"], m["body_f"], s["world_f"], s["xpos"],
                          s["xmat"], s["cvel"], m["tri"], m["body_tri"], m["fl"], s["fluid_f"],
                          s["xfrc_fluid"], s["subvol"], s["ncut"])
        ti.sync()
        return time.process_time() - c0

    return run


def floating(model_path, repeat):
    """bench_water's scene: the fluid stage alone and the water step with and without it."""
    from benchmarks.bench_core import controls

    model = tiphys.load_mjcf(model_path)
    W = 256
    sim = tiphys.Simulator(model, W, water=tiphys.Water(level=0.2), iterations=10)
    u = controls(model, W, 700, model.timestep)
    k = 0

    def steps(n):
        nonlocal k
        c0 = time.process_time()
        for _ in range(n // 10):
            sim.set_ctrl(u[:, k])
            sim.step(10)
            k += 10
        sim.qpos()
        return (time.process_time() - c0) / (W * n) * 1e6

    steps(300)
    run = fluid_timer(sim)
    run(1)
    fluid_us = min(run(repeat) for _ in range(15)) / (W * repeat) * 1e6
    ncut = float(sim.all_arrays()[1]["ncut"].to_numpy().mean())
    on = steps(200)
    oi = sim._opt_i.to_numpy()
    oi[2] = 0
    sim._opt_i.from_numpy(oi)
    off = steps(200)
    return {"benchmark": "fluid stage, floating", "n_worlds": W, "triangles_per_dog": sim.n_triangles,
            "cut_triangles_per_dog": ncut, "fluid_cpu_us_per_world_call": round(fluid_us, 2),
            "water_step_cpu_us": round(on, 2), "step_without_fluid_cpu_us": round(off, 2)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", choices=("swim", "float"), default="swim")
    ap.add_argument("--model", default=os.path.join("out", "dog", "dog.xml"))
    ap.add_argument("--genomes", type=int, default=64)
    ap.add_argument("--episode", type=float, default=1.0)
    ap.add_argument("--repeat", type=int, default=50)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args(argv)
    with stdout_to_stderr():
        tiphys.init("cpu", threads=a.threads)
    if a.scene == "float":
        print(json.dumps(floating(a.model, min(a.repeat, 20)), indent=1))
        return
    from dog.controller import ControllerSpec
    from evolution.evaluate import Evaluator
    from evolution.tasks import get_task

    with np.load(os.path.join(SHIPPED, "swim.npz")) as z:
        genome, hidden = z["genome"], tuple(int(x) for x in z["hidden"])
    task = replace(get_task("swim"), duration_s=a.episode)
    ev = Evaluator(task, a.genomes, ControllerSpec(hidden=hidden))
    G = genome[None] + np.random.default_rng(0).normal(0.0, 0.02, (a.genomes, len(genome)))
    ev.run(G)  # compiles, and leaves the dogs swimming
    c0 = time.process_time()
    ev.run(G)
    step_cpu = time.process_time() - c0
    sim = ev.worlds.sim
    W, steps = sim.n_worlds, ev.n_control * ev.worlds.physics_per_control
    run = fluid_timer(sim)
    run(1)
    best_cpu, best_wall = np.inf, np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        best_cpu = min(best_cpu, run(a.repeat))
        best_wall = min(best_wall, time.perf_counter() - t0)
    fluid_us = best_cpu / (W * a.repeat) * 1e6
    step_us = step_cpu / (W * steps) * 1e6
    print(json.dumps({"benchmark": "fluid stage", "n_worlds": W, "triangles_per_dog": sim.n_triangles,
                      "threads": a.threads, "fluid_cpu_us_per_world_call": round(fluid_us, 2),
                      "evaluation_cpu_us_per_dog_step": round(step_us, 2),
                      "fluid_share_of_evaluation": round(fluid_us / step_us, 3),
                      "fluid_triangles_per_s": round(W * a.repeat * sim.n_triangles / best_wall),
                      "submerged_fraction": round(float(sim.submerged_fraction()[:, 1:].mean()), 3)}, indent=1))


if __name__ == "__main__":
    main()
