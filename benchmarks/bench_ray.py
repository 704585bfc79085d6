"""Ray throughput: one generation's evaluation locally against Ray with 1 and 2 local workers.

The local run is the reference (one process, Taichi on all cores); each Ray worker owns one Taichi
runtime with ``--threads`` threads and one Evaluator of ``population / workers`` genomes. Every
configuration evaluates the same genomes after one warm-up generation (kernel loading), and the
fitness must be identical to the local one. Prints JSON: seconds per generation, dog-steps/s and
the ratio to local.

    python -m benchmarks.bench_ray [--task walk] [--population 64] [--episode 2] [--repeats 2]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import tiphys
from evolution.config import EvolveConfig
from evolution.distributed import RayEvaluator
from evolution.evaluate import build_evaluator


def _time(ev, X, repeats):
    ev.evaluate(X)  # warm-up: kernel loading, first touches
    best, fit = np.inf, None
    for _ in range(repeats):
        s0, t0 = ev.steps_done, time.perf_counter()
        fit = ev.evaluate(X)
        dt = time.perf_counter() - t0
        if dt < best:
            best, steps = dt, ev.steps_done - s0
    return best, steps, fit


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="walk")
    p.add_argument("--population", type=int, default=64)
    p.add_argument("--episode", type=float, default=2.0, help="episode length (s)")
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--threads", type=int, default=1, help="Taichi threads per Ray worker")
    a = p.parse_args(argv)
    import ray

    tiphys.init("cpu")
    cfg = EvolveConfig(task=a.task, population=a.population, episode_s=a.episode)
    local = build_evaluator(cfg, a.population)
    X = np.random.default_rng(0).normal(0.0, 0.3, (a.population, local.spec.genome_length))
    t, steps, ref = _time(local, X, a.repeats)
    out = {"task": a.task, "population": a.population, "episode_s": a.episode,
           "local": {"s_per_generation": round(t, 3), "dog_steps_per_s": round(steps / t)}}
    ray.init(include_dashboard=False, log_to_driver=False, logging_level="ERROR")
    for workers in (1, 2):
        ev = RayEvaluator(cfg, a.population, workers=workers, threads=a.threads)
        tw, sw, fit = _time(ev, X, a.repeats)
        ev.close()
        out[f"ray_{workers}_workers"] = {"s_per_generation": round(tw, 3), "dog_steps_per_s": round(sw / tw),
                                         "ratio_to_local": round(t / tw, 3),
                                         "same_fitness": bool(np.array_equal(fit, ref))}
    ray.shutdown()
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
