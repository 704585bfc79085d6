"""Water benchmark: the quadruped floating with every fluid effect on, tiphys against MuJoCo.

tiphys: per-triangle buoyancy, pressure drag, skin friction and air drag on every surface
triangle. MuJoCo (same file, same timestep, same controls, ``rollout`` on the same number of
threads): its inertia-box fluid model and its ellipsoid model (``fluidshape="ellipsoid"``), with
density 1000 and viscosity 0.0009, each with the Euler and the implicitfast integrator. Prints
JSON: dog-steps/s and triangles/s for tiphys, dog-steps/s for each MuJoCo setting, and the ratio
to MuJoCo's fastest.

    python -m benchmarks.bench_water [--worlds 64,256] [--steps 300] [--threads 2] [--resolution 1]
                                     [--iterations 30] [--rounds R] [--fluid-share]

``--iterations``: tiphys's PGS iterations (the engine's default 30; the dog evolves with 10).
``--fluid-share``: also time tiphys's fluid stage alone (a kernel calling only it, on each round's
final state, as bench_fluid does) against the step's CPU time, and report what share of a water
step it is and the rate a free fluid stage would leave (``tiphys_steps_per_s_fluid_free``) over
MuJoCo's fastest: how far the rigid-body step alone is from the water goal (CPU only).
``--rounds R``: tiphys and the four MuJoCo settings alternated R times at each size; the rates are
then each one's best, and ``ratio_median_of_rounds`` the median over rounds of tiphys's rate over
the fastest MuJoCo setting of the same round.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from benchmarks.bench_core import DEFAULT_MODEL, bench_mujoco, controls
from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import tiphys


def bench_tiphys(path, n_worlds, n_steps, resolution, chunk=10, iterations=30, fluid_share=False):
    """tiphys's rate (dog-steps/s), triangles per dog, mean submerged fraction; with
    ``fluid_share``, also the step's and the fluid stage's CPU µs (per dog-step, per world-call)."""
    model = tiphys.load_mjcf(path)
    sim = tiphys.Simulator(model, n_worlds, water=tiphys.Water(level=0.2, resolution=resolution),
                           iterations=iterations)
    u = controls(model, n_worlds, n_steps, model.timestep)
    sim.set_ctrl(u[:, 0])
    sim.compile()
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(0, n_steps, chunk):
        sim.set_ctrl(u[:, k])
        sim.step(chunk)
    sim.qpos()
    dt, dc = time.perf_counter() - t0, time.process_time() - c0
    out = (n_worlds * n_steps / dt, sim.n_triangles, float(sim.submerged_fraction()[0, 1:].mean()))
    if not fluid_share:
        return out
    from benchmarks.bench_fluid import fluid_timer

    run = fluid_timer(sim)
    run(1)
    reps = 10
    fluid_us = min(run(reps) for _ in range(5)) / (n_worlds * reps) * 1e6
    return out + (dc / (n_worlds * n_steps) * 1e6, fluid_us)


def mujoco_variant(path, ellipsoid: bool) -> str:
    xml = open(path).read()
    xml = xml.replace('<option timestep="0.002" gravity="0 0 -9.81"/>',
                      '<option timestep="0.002" gravity="0 0 -9.81" density="1000" viscosity="0.0009"/>')
    if ellipsoid:
        xml = xml.replace('<geom type="capsule" density="970"',
                          '<geom type="capsule" fluidshape="ellipsoid" density="970"')
    assert 'density="1000"' in xml
    return xml


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default="64,256")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--resolution", type=int, default=1)
    ap.add_argument("--iterations", type=int, default=30)
    ap.add_argument("--arch", default="cpu")
    ap.add_argument("--model", default=DEFAULT_MODEL)
    ap.add_argument("--rounds", type=int, default=1, help="alternate the engines this many times")
    ap.add_argument("--fluid-share", action="store_true",
                    help="also time the fluid stage alone: its share of the step, the rate without it")
    a = ap.parse_args(argv)
    with stdout_to_stderr():
        arch = tiphys.init(a.arch, threads=a.threads)
    out = {"benchmark": "water quadruped", "arch": arch, "threads": a.threads, "steps": a.steps,
           "tiphys_iterations": a.iterations, "rounds": a.rounds, "results": []}
    try:
        import mujoco
        integrators = {"euler": mujoco.mjtIntegrator.mjINT_EULER,
                       "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST}
    except ImportError:
        integrators = {}
    xmls = {shape: mujoco_variant(a.model, shape == "ellipsoid") for shape in ("inertia_box", "ellipsoid")}
    for n in (int(x) for x in a.worlds.split(",")):
        tps, mj, ratios, shares = [], {}, [], []
        for _ in range(max(a.rounds, 1)):
            tp, ntri, frac, *cpu = bench_tiphys(a.model, n, a.steps, a.resolution, iterations=a.iterations,
                                                fluid_share=a.fluid_share)
            tps.append(tp)
            if cpu:
                shares.append(cpu)
            fastest = 0.0
            for shape, xml in xmls.items():
                for name, integ in integrators.items():
                    s = bench_mujoco(None, n, a.steps, a.threads, xml=xml, integrator=integ)
                    key = f"mujoco_{shape}_{name}_steps_per_s"
                    mj[key] = max(mj.get(key, 0.0), s)
                    fastest = max(fastest, s)
            if fastest:
                ratios.append(tp / fastest)
        tp = max(tps)
        row = {"n_worlds": n, "triangles_per_dog": ntri, "tiphys_steps_per_s": round(tp),
               "tiphys_triangles_per_s": round(tp * ntri), "mean_submerged_fraction": round(frac, 3),
               **{k: round(v) for k, v in mj.items()}}
        if shares:
            # the round whose step was cheapest in CPU time, and the median share over rounds
            step_us, fluid_us = min(shares)
            share = float(np.median([f / s for s, f in shares]))
            row.update({"tiphys_step_cpu_us": round(step_us, 2), "tiphys_fluid_cpu_us": round(fluid_us, 2),
                        "fluid_share_of_step": round(share, 3),
                        "tiphys_steps_per_s_fluid_free": round(tp / (1.0 - share))})
        if mj:
            row["ratio_tiphys_over_fastest_mujoco"] = round(tp / max(mj.values()), 3)
            if a.rounds > 1:
                row["ratio_median_of_rounds"] = round(float(np.median(ratios)), 3)
            if shares:
                row["ratio_fluid_free_over_fastest_mujoco"] = round(tp / (1.0 - share) / max(mj.values()), 3)
        out["results"].append(row)
        print(json.dumps(row), file=sys.stderr)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
