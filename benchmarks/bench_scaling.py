"""Scaling: dog-steps/s against n_worlds (land) and against triangles per dog (water), and the
memory one world's state takes.

The model is the engine benchmark quadruped (the same file bench_core and bench_water step in
MuJoCo), with the same open-loop controls. Every size steps for about the same wall time (at least
``--min-steps`` steps), so that small batches are not dominated by one launch. Prints one JSON object.

    python -m benchmarks.bench_scaling [--worlds 1,4,16,64,256,1024,4096] [--resolutions 1,2,3]
                                       [--water-worlds 256] [--threads 2] [--arch cpu]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from benchmarks.bench_core import DEFAULT_MODEL, controls
from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import tiphys


def measure(model, n_worlds, water=None, target_steps=200_000, min_steps=100, chunk=10):
    """(dog-steps/s, steps run, bytes per world, triangles per dog, worlds failed)."""
    sim = tiphys.Simulator(model, n_worlds, water=water)
    n_steps = max(min_steps, chunk * (-(-target_steps // (n_worlds * chunk))))
    u = controls(model, n_worlds, n_steps, model.timestep)
    sim.set_ctrl(u[:, 0])
    sim.step(chunk)  # compile (or load) and warm up
    sim.reset()
    t0 = time.perf_counter()
    for k in range(0, n_steps, chunk):
        sim.set_ctrl(u[:, k])
        sim.step(chunk)
    sim.qpos()  # synchronise
    rate = n_worlds * n_steps / (time.perf_counter() - t0)
    return rate, n_steps, sim.memory_per_world(), sim.n_triangles, int(sim.failed().sum())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default="1,4,16,64,256,1024,4096")
    ap.add_argument("--resolutions", default="1,2,3", help="water mesh resolutions (triangles per dog grow)")
    ap.add_argument("--water-worlds", type=int, default=256)
    ap.add_argument("--target-steps", type=int, default=200_000, help="dog-steps per measurement")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--arch", default="cpu")
    ap.add_argument("--model", default=DEFAULT_MODEL)
    a = ap.parse_args(argv)
    with stdout_to_stderr():
        arch = tiphys.init(a.arch, threads=a.threads)
    model = tiphys.load_mjcf(a.model)
    out = {"benchmark": "scaling", "model": model.source, "arch": arch, "threads": a.threads,
           "land": [], "water": []}
    for n in (int(x) for x in a.worlds.split(",") if x):
        rate, steps, mem, _, failed = measure(model, n, target_steps=a.target_steps)
        row = {"n_worlds": n, "steps": steps, "dog_steps_per_s": round(rate), "bytes_per_world": mem,
               "failed": failed}
        out["land"].append(row)
        print(json.dumps(row), file=sys.stderr)
    for r in (int(x) for x in a.resolutions.split(",") if x):
        water = tiphys.Water(level=0.2, resolution=r)
        rate, steps, mem, ntri, failed = measure(model, a.water_worlds, water, target_steps=a.target_steps)
        row = {"resolution": r, "n_worlds": a.water_worlds, "triangles_per_dog": ntri, "steps": steps,
               "dog_steps_per_s": round(rate), "triangles_per_s": round(rate * ntri), "bytes_per_world": mem,
               "failed": failed}
        out["water"].append(row)
        print(json.dumps(row), file=sys.stderr)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
