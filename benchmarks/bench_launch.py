"""Bound launches and host views (tiphys.launch, tiphys.hostmem) against Taichi's own calls, on real evaluations.

Evaluates a shipped behaviour on its task's evaluation conditions, ``--genomes`` genomes at a time
(1: one genome on its few conditions, as ``dogevo eval``, replays and videos run; 64: a
population), alternating the bound launches and the plain Taichi call ``--pairs`` times in one
process. Prints JSON: the best and median wall time of each, CPU µs per dog-step (wall x threads),
the speed-up of the best times, and whether the fitness came out bit-identical.

    python -m benchmarks.bench_launch [--task walk] [--genomes 1] [--episode 4.0] [--pairs 3] [--threads 2]
"""

import argparse
import json
import os
import time
from dataclasses import replace

import numpy as np

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import tiphys

SHIPPED = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "evolution", "behaviours")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="walk", help="a shipped behaviour (its genome is evaluated)")
    ap.add_argument("--genomes", type=int, default=1)
    ap.add_argument("--episode", type=float, default=4.0, help="seconds simulated per evaluation")
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args(argv)
    with stdout_to_stderr():
        tiphys.init("cpu", threads=a.threads)
    import tiphys.launch as launch
    from dog.controller import ControllerSpec
    from evolution.evaluate import Evaluator
    from evolution.tasks import get_task

    with np.load(os.path.join(SHIPPED, f"{a.task}.npz")) as z:
        task = replace(get_task(str(z["task"])), duration_s=a.episode)
        spec = ControllerSpec(hidden=tuple(int(h) for h in z["hidden"]))
        genome = z["genome"]
    rng = np.random.default_rng(0)
    G = genome[None] + np.concatenate([np.zeros((1, len(genome))),
                                       rng.normal(0.0, 0.02, (a.genomes - 1, len(genome)))])
    ev = Evaluator(task, a.genomes, spec, conditions="evaluate")
    ev.run(G)  # compile / load the kernels and bind them
    times, fit = {"bound": [], "plain": []}, {}
    for _ in range(a.pairs):
        for name, disabled in (("bound", False), ("plain", True)):
            launch._DISABLED = disabled
            t0 = time.perf_counter()
            fit[name] = ev.run(G)
            times[name].append(time.perf_counter() - t0)
    launch._DISABLED = False
    steps = ev.n_control * ev.worlds.physics_per_control * ev.worlds.n_worlds
    us = {k: min(v) / steps * a.threads * 1e6 for k, v in times.items()}
    print(json.dumps({
        "benchmark": "bound launches", "task": a.task, "genomes": a.genomes, "worlds": ev.worlds.n_worlds,
        "episode_s": a.episode, "threads": a.threads,
        **{f"{k}_s_best": round(min(v), 4) for k, v in times.items()},
        **{f"{k}_s_median": round(float(np.median(v)), 4) for k, v in times.items()},
        **{f"{k}_cpu_us_per_dog_step": round(v, 2) for k, v in us.items()},
        "speedup": round(us["plain"] / us["bound"], 3),
        "bit_identical": bool(np.array_equal(fit["bound"], fit["plain"], equal_nan=True)),
    }, indent=1))


if __name__ == "__main__":
    main()
