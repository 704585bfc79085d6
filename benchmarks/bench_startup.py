"""Start-up: from ``dogevo evolve`` to the end of its first generation, warm and cold Taichi cache.

Runs ``dogevo evolve TASK --population 4 --generations 1`` with ``episode_s = 0.1`` on the named
training conditions from the neutral genome (so that the evaluation itself is negligible) in a
fresh interpreter ``--runs`` times, and measures each run's wall time from the process's start to
its exit (the aim: 5 s with a warm cache).
Each child also times, per Taichi kernel, its frontend (``Kernel.materialize``: the Python AST to
Taichi's IR, paid again in every process because the cache is looked up by that IR) and its first
launch (with a warm cache: LLVM's work on the cached IR; with a cold one, the whole compilation).
``--cold`` adds one run with an empty ``TI_OFFLINE_CACHE_FILE_PATH`` (a minute or two). ``--tree
DIR`` runs another checkout's packages (a worktree of an older commit), for an A/B alternated with
this one's (``--runs`` each); ``--llvm-options STR`` instead runs this checkout with
``TIPHYS_LLVM_OPTIONS=STR`` as the other (``--llvm-options ""``: LLVM's default code generation,
with Loop Strength Reduction; tiphys/runtime/llvm_options.py). Prints JSON.

    python -m benchmarks.bench_startup [--task stand-up] [--runs 3] [--cold] [--tree DIR | --llvm-options STR]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# the child: Taichi's kernel entry points wrapped to time each kernel's frontend and first launch,
# then the command line's own main(); the timings go to the file named by argv[1]
CHILD = r"""
import atexit, json, sys, time
t0 = time.perf_counter()
from taichi.lang import kernel_impl
kernels = {}
materialize, launch = kernel_impl.Kernel.materialize, kernel_impl.Kernel.launch_kernel
def timed_materialize(self, key=None, args=None, arg_features=None):
    new = key not in self.compiled_kernels
    t = time.perf_counter()
    out = materialize(self, key, args, arg_features)
    if new:
        k = kernels.setdefault(self.func.__name__, {"frontend_s": 0.0, "first_launch_s": 0.0})
        k["frontend_s"] += time.perf_counter() - t
    return out
launched = set()
def timed_launch(self, t_kernel, *a, **kw):
    t = time.perf_counter()
    out = launch(self, t_kernel, *a, **kw)
    if id(t_kernel) not in launched:
        launched.add(id(t_kernel))
        k = kernels.setdefault(self.func.__name__, {"frontend_s": 0.0, "first_launch_s": 0.0})
        k["first_launch_s"] += time.perf_counter() - t
    return out
kernel_impl.Kernel.materialize, kernel_impl.Kernel.launch_kernel = timed_materialize, timed_launch
def report():
    llvm = sys.modules.get("tiphys.runtime.llvm_options")
    with open(sys.argv[1], "w") as f:
        json.dump({"in_process_s": time.perf_counter() - t0, "kernels": kernels,
                   "llvm_options": list(llvm.in_effect()) if llvm else None}, f)
atexit.register(report)
from evolution.cli import main
sys.exit(main(sys.argv[2:]))
"""


def one_run(tree: str, task: str, cache: str | None, extra_env: dict | None = None) -> dict:
    """Wall time of one child process (``extra_env``: variables set for it) and its per-kernel
    timings (seconds)."""
    with tempfile.TemporaryDirectory() as tmp:
        cfg = os.path.join(tmp, "tiny.toml")
        with open(cfg, "w") as f:
            f.write('episode_s = 0.1\ninit = "neutral"\ntrain_starts = 0\nvalidation_starts = 0\n')
        out = os.path.join(tmp, "timings.json")
        env = dict(os.environ, PYTHONPATH=tree + os.pathsep + os.environ.get("PYTHONPATH", ""), **(extra_env or {}))
        if cache is not None:
            env["TI_OFFLINE_CACHE_FILE_PATH"] = cache
        cmd = [sys.executable, "-c", CHILD, out, "evolve", task, "--population", "4", "--generations", "1",
               "--config", cfg, "--out", os.path.join(tmp, "run")]
        t = time.perf_counter()
        subprocess.run(cmd, cwd=tmp, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wall = time.perf_counter() - t
        with open(out) as f:
            timings = json.load(f)
    ks = timings["kernels"]
    big = {k: {a: round(b, 3) for a, b in v.items()} for k, v in ks.items()
           if v["frontend_s"] + v["first_launch_s"] > 0.05}
    small = [v["frontend_s"] + v["first_launch_s"] for k, v in ks.items() if k not in big]
    return {"wall_s": round(wall, 2), "in_process_s": round(timings["in_process_s"], 2),
            "llvm_options": timings.get("llvm_options"), "kernels": big,
            "other_kernels": {"count": len(small), "total_s": round(sum(small), 3)}}


def summary(runs: list) -> dict:
    walls = [r["wall_s"] for r in runs]
    return {"wall_s_best": min(walls), "wall_s_median": round(statistics.median(walls), 2),
            "wall_s": walls, "runs": runs}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="stand-up")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--cold", action="store_true", help="one more run with an empty Taichi cache")
    other = ap.add_mutually_exclusive_group()
    other.add_argument("--tree", help="another checkout, alternated with this one")
    other.add_argument("--llvm-options", help="this checkout with TIPHYS_LLVM_OPTIONS set to this, alternated")
    a = ap.parse_args(argv)
    variants = {"this": (ROOT, None)}
    if a.tree:
        variants["other"] = (os.path.abspath(a.tree), None)
    elif a.llvm_options is not None:
        variants["other"] = (ROOT, {"TIPHYS_LLVM_OPTIONS": a.llvm_options})
    for tree, env in variants.values():  # warm the cache (and the .pyc files) first
        one_run(tree, a.task, None, env)
    warm = {name: [] for name in variants}
    for _ in range(a.runs):
        for name, (tree, env) in variants.items():
            warm[name].append(one_run(tree, a.task, None, env))
    out = {"benchmark": "start-up", "task": a.task, "command": f"dogevo evolve {a.task} --population 4 "
           "--generations 1 (episode_s = 0.1)", "warm": {name: summary(r) for name, r in warm.items()}}
    if "other" in variants:
        out["other"] = a.tree or f"TIPHYS_LLVM_OPTIONS={a.llvm_options!r}"
        out["ratio_other_over_this_median"] = round(out["warm"]["other"]["wall_s_median"]
                                                    / out["warm"]["this"]["wall_s_median"], 3)
    if a.cold:
        with tempfile.TemporaryDirectory() as cache:
            out["cold"] = one_run(ROOT, a.task, cache)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
