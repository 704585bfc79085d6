"""Pausing decided worlds: one generation of an evolution with and without ``pause_down_s``.

A population around a behaviour (the first generation of its recipe: ``--sigma`` around the shipped
genome) is evaluated on one generation's draw of training starts, alternately with pause_down_s 0
(every world simulated to the end) and ``--pause`` s (a world fallen that long is paused, its
fitness accumulating at the pose it lies in). Prints JSON: the wall time of each (best of
``--repeat``, the same machine and run, so the ratio is the measure), the share of worlds paused
and of world-time saved, and how far the fitness moved: Spearman's rank correlation between the two
and the overlap of the best quarter (what an optimiser selects).

    python -m benchmarks.bench_pause [--task walk] [--population 64] [--starts 16] [--pause 1.0]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import tiphys


def ranks(x):
    r = np.empty(len(x))
    r[np.argsort(x, kind="stable")] = np.arange(len(x))
    return r


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="walk")
    p.add_argument("--population", type=int, default=64)
    p.add_argument("--starts", type=int, default=16)
    p.add_argument("--sigma", type=float, default=0.05)
    p.add_argument("--pause", type=float, default=1.0)
    p.add_argument("--repeat", type=int, default=2)
    a = p.parse_args(argv)
    with stdout_to_stderr():
        tiphys.init("cpu")
    from evolution.behaviours import load_behaviour
    from evolution.evaluate import Evaluator
    from evolution.starts import draw

    task, spec, g = load_behaviour(a.task)
    G = g + a.sigma * np.random.default_rng(0).standard_normal((a.population, len(g)))
    conds = draw(task, a.starts, 0, "train", 0)
    evs = {0.0: Evaluator(task, a.population, spec, conditions=conds),
           a.pause: Evaluator(task, a.population, spec, conditions=conds, pause_down_s=a.pause)}
    fit, wall, paused = {}, {k: [] for k in evs}, 0.0
    for ev in evs.values():
        ev.evaluate(G[:1])  # compile and warm up
    for _ in range(a.repeat):
        for k, ev in evs.items():
            t0 = time.perf_counter()
            fit[k] = ev.evaluate(G)
            wall[k].append(time.perf_counter() - t0)
            if k:
                paused = float(np.mean(ev.worlds.sim.paused()))
    f0, f1 = fit[0.0], fit[a.pause]
    rho = float(np.corrcoef(ranks(f0), ranks(f1))[0, 1])
    q = max(1, a.population // 4)
    overlap = len(set(np.argsort(f0)[:q]) & set(np.argsort(f1)[:q])) / q
    t0, t1 = min(wall[0.0]), min(wall[a.pause])
    print(json.dumps({"task": a.task, "population": a.population, "starts": a.starts, "pause_down_s": a.pause,
                      "wall_s_full": round(t0, 3), "wall_s_paused": round(t1, 3), "speedup": round(t0 / t1, 3),
                      "worlds_paused": round(paused, 3), "fitness_rank_correlation": round(rho, 4),
                      "best_quarter_overlap": round(overlap, 3)}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
