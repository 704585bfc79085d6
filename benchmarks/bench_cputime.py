"""Land step rate per CPU-second: the number to compare two engine versions on a shared machine.

bench_core's setting (the dog's 10 PGS iterations, its open-loop controls, 1,000 steps in chunks
of 10), timed by the process's CPU time over all threads as well as by the wall clock. A
neighbour taking the cores lowers the wall-clock rate but not (much) the CPU-time one, so two
commits alternated with this give their ratio even when bench_core's absolute numbers (and
MuJoCo's) swing. Prints JSON with the best of ``--repeat`` runs.

    python -m benchmarks.bench_cputime [--worlds 256] [--steps 1000] [--repeat 3] [--model FILE]
"""

from __future__ import annotations

import argparse
import json
import time

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import tiphys

from .bench_core import DEFAULT_MODEL, controls


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=256)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--iterations", type=int, default=10)
    ap.add_argument("--model", default=DEFAULT_MODEL)
    a = ap.parse_args(argv)
    with stdout_to_stderr():
        tiphys.init("cpu")
        model = tiphys.load_mjcf(a.model)
    W, n = a.worlds, a.steps - a.steps % 10
    sim = tiphys.Simulator(model, W, iterations=a.iterations)
    u = controls(model, W, n, model.timestep)
    sim.set_ctrl(u[:, 0])
    sim.step(10)  # compile
    per_cpu = per_wall = 0.0
    for _ in range(a.repeat):
        sim.reset()
        t0, c0 = time.perf_counter(), time.process_time()
        for k in range(0, n, 10):
            sim.set_ctrl(u[:, k])
            sim.step(10)
        sim.qpos()  # synchronise
        per_cpu = max(per_cpu, W * n / (time.process_time() - c0))
        per_wall = max(per_wall, W * n / (time.perf_counter() - t0))
    print(json.dumps({"benchmark": "land step per CPU-second", "model": a.model, "n_worlds": W, "steps": n,
                      "iterations": a.iterations, "dog_steps_per_cpu_s": round(per_cpu),
                      "dog_steps_per_wall_s": round(per_wall), "failed": int(sim.failed().sum())}, indent=1))


if __name__ == "__main__":
    main()
