"""Racing over the training starts: one generation of an evolution with and without ``race_starts``.

A population around a behaviour (the first generation of its recipe: ``--sigma`` around the shipped
genome) is evaluated on one generation's draw of ``--starts`` training starts, alternately on all
of them and raced (every genome on the first ``--race`` starts, the best ``--keep`` share on the
rest; evolution/racing.py), with the recipe's timestep. Prints JSON: the wall time of each (best of
``--repeat``, the same machine and run, so the ratio is the measure), the dog-steps simulated, and
how much of what an optimiser selects survives the cut: the overlap of the best half (CMA-ES's
parents) and of the best quarter under the two rankings (a survivor's fitness is the one it has
without racing, so the survivors keep their order).

    python -m benchmarks.bench_race [--task stand-up] [--population 64] [--starts 16] [--race 8] [--keep 0.5]
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace

import numpy as np

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import tiphys


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="stand-up")
    p.add_argument("--population", type=int, default=64)
    p.add_argument("--starts", type=int, default=16)
    p.add_argument("--race", type=int, default=8)
    p.add_argument("--keep", type=float, default=0.5)
    p.add_argument("--sigma", type=float, default=0.05)
    p.add_argument("--repeat", type=int, default=2)
    a = p.parse_args(argv)
    with stdout_to_stderr():
        tiphys.init("cpu")
    from evolution.behaviours import load_behaviour
    from evolution.config import load_config
    from evolution.evaluate import build_evaluator

    _, _, g = load_behaviour(a.task)
    cfg = replace(load_config(None, task=a.task), population=a.population, train_starts=a.starts)
    G = g + a.sigma * np.random.default_rng(0).standard_normal((a.population, len(g)))
    evs = {"all": build_evaluator(cfg, a.population),
           "raced": build_evaluator(replace(cfg, race_starts=a.race, race_keep=a.keep), a.population)}
    fit, wall, steps = {}, {k: [] for k in evs}, {}
    for ev in evs.values():
        ev.evaluate(G[:1], generation=0)  # compile and warm up
    for _ in range(a.repeat):
        for k, ev in evs.items():
            before = ev.steps_done
            t0 = time.perf_counter()
            fit[k] = ev.evaluate(G, generation=0)
            wall[k].append(time.perf_counter() - t0)
            steps[k] = ev.steps_done - before
    f0, f1 = fit["all"], fit["raced"]
    half, quarter = max(1, a.population // 2), max(1, a.population // 4)
    top = {n: len(set(np.argsort(f0)[:n]) & set(np.argsort(f1)[:n])) / n for n in (half, quarter)}
    t0, t1 = min(wall["all"]), min(wall["raced"])
    print(json.dumps({"task": a.task, "population": a.population, "starts": a.starts, "race_starts": a.race,
                      "race_keep": a.keep, "timestep": cfg.timestep, "wall_s_all": round(t0, 3),
                      "wall_s_raced": round(t1, 3), "speedup": round(t0 / t1, 3),
                      "dog_steps_all": steps["all"], "dog_steps_raced": steps["raced"],
                      "best_half_overlap": round(top[half], 3), "best_quarter_overlap": round(top[quarter], 3)},
                     indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
