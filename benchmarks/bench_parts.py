"""Two halves at once: a land and a water recipe run one after the other in one process each of all
the cores (what ``dogevo reproduce`` does), against both at once in two processes of
``--threads-each`` threads each (``dogevo reproduce --part land`` and ``--part water`` side by side).

Each run is the task's recipe (evolution/recipes.py) cut to ``--generations``, seed 0, in a fresh
interpreter, with its kernels compiled beforehand for both thread counts (``dogevo compile``), so
that compilation is not timed. Prints JSON: the wall time of each way (the same machine and run,
so the ratio is the measure), each run's own wall time, and whether both ways gave the same best
fitness and genome (the physics is bit for bit the same at any thread count).

    python -m benchmarks.bench_parts [--land stand] [--water swim] [--generations 4] [--threads-each T]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

from evolution.precompile import ROOT, evaluation_job, run_jobs

RUN = """
import json, sys
import numpy as np
import tiphys
tiphys.init("cpu", threads={threads})
from evolution.config import load_config
from evolution.run import evolve
cfg = load_config(None, task={task!r}, generations={generations}, seed=0)
s = evolve(cfg, {out!r})
with np.load({out!r} + "/best.npz") as z:
    g = np.asarray(z["genome"])
print(json.dumps({{"wall_s": s["wall_s"], "best_fitness": s["best_fitness"], "genome_sum": float(g.sum())}}))
"""


def start(task: str, generations: int, threads: int, out: str) -> subprocess.Popen:
    code = RUN.format(task=task, generations=generations, threads=threads, out=out)
    return subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)


def finish(p: subprocess.Popen) -> dict:
    out, _ = p.communicate()
    if p.returncode != 0:
        raise RuntimeError(f"bench_parts: a run failed (exit status {p.returncode})")
    return json.loads(out.strip().splitlines()[-1])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--land", default="stand")
    p.add_argument("--water", default="swim")
    p.add_argument("--generations", type=int, default=4)
    p.add_argument("--threads-each", type=int, help="threads of each process at once (default: half the cores)")
    a = p.parse_args(argv)
    cores = os.cpu_count() or 1
    half = a.threads_each or max(1, cores // 2)
    run_jobs([evaluation_job(m, threads=t) for m in ("land", "water") for t in sorted({cores, half})], parallel=1)
    tasks = (a.land, a.water)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        one = [finish(start(t, a.generations, cores, os.path.join(tmp, f"one-{t}"))) for t in tasks]
        t1 = time.perf_counter()
        procs = [start(t, a.generations, half, os.path.join(tmp, f"two-{t}")) for t in tasks]
        two = [finish(q) for q in procs]
        t2 = time.perf_counter()
    same = all(x["best_fitness"] == y["best_fitness"] and x["genome_sum"] == y["genome_sum"] for x, y in zip(one, two))
    print(json.dumps({
        "tasks": list(tasks), "generations": a.generations, "cores": cores,
        "one_after_the_other": {"threads": cores, "wall_s": round(t1 - t0, 1),
                                "runs_s": [round(x["wall_s"], 1) for x in one]},
        "at_once": {"threads_each": half, "wall_s": round(t2 - t1, 1), "runs_s": [round(x["wall_s"], 1) for x in two]},
        "speedup": round((t1 - t0) / (t2 - t1), 3), "same_results": same}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
