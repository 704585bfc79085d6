"""Two engine versions in one process, alternated: their step-time ratio on a shared machine.

bench_cputime alternates separate processes; on a machine whose neighbours change the CPU time of
the same run by 40% from one minute to the next that is not enough. Here both versions' ``tiphys``
packages are imported side by side under two names (Taichi initialised once), each steps its own
population of the same model with bench_core's controls, and 200-step runs of the two alternate
``--reps`` times (CPU time over all threads, in thread-µs per dog-step). Its A/A check (the same
tree twice) gave ratios of 1.02 (best) and 1.06 (median of the pairwise ratios): differences under
about 6% are noise. OLD and NEW are git revisions of this repository or directories that hold a
``tiphys`` package; NEW defaults to the working tree. Prints JSON.

    python -m benchmarks.bench_ab OLD [NEW] [--reps 20] [--worlds 256] [--water [--level 0.5]] [--model FILE]
                                  [--posture lie-right]

``--water``: the quadruped floating at level 0.5 (every fluid effect on every triangle) instead of
the dog (``--model``, default ``out/dog/dog.xml`` from ``dogevo export-mjcf out/dog``); ``--level
0.2`` is bench_water's scene, where the waterline cuts about a fifth of the triangles.
``--posture lie-right``: every run starts from that posture of dog/postures.py (the stand-up
task's lying start: ~10 contacts per dog, 3-4 with an impulse, against the walking scene's 4 and 1).
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np

from evolution.quiet import stdout_to_stderr

from .bench_core import DEFAULT_MODEL, controls

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STEPS = 200


def _package(source: str, name: str, into: str) -> None:
    """Put version ``source``'s tiphys package at into/name."""
    dest = os.path.join(into, name)
    if os.path.isdir(os.path.join(source, "tiphys")):
        shutil.copytree(os.path.join(source, "tiphys"), dest)
        return
    tar = subprocess.run(["git", "-C", ROOT, "archive", source, "tiphys"], capture_output=True)
    if tar.returncode != 0:
        sys.exit(f"bench_ab: {source!r} is neither a directory with a tiphys package nor a git revision "
                 f"({tar.stderr.decode().strip()})")
    unpack = os.path.join(into, "_" + name)
    os.makedirs(unpack)
    subprocess.run(["tar", "-x", "-C", unpack], input=tar.stdout, check=True)
    shutil.move(os.path.join(unpack, "tiphys"), dest)


def import_versions(old: str, new: str, into: str):
    """Versions ``old`` and ``new``'s tiphys packages imported side by side as tiphys_old and
    tiphys_new (from copies under ``into``), on one Taichi runtime started on the CPU."""
    _package(old, "tiphys_old", into)
    _package(new, "tiphys_new", into)
    sys.path.insert(0, into)
    warnings.simplefilter("ignore")
    with stdout_to_stderr():
        t_old = importlib.import_module("tiphys_old")
        t_new = importlib.import_module("tiphys_new")
        t_old.init("cpu")
        t_new.backend._state.update(t_old.backend._state)  # one Taichi runtime, already started
    return t_old, t_new


def alternate(runs: dict, reps: int):
    """Call the two timed runs ``runs`` (name -> function returning its µs) ``reps`` times each, in
    turn, the order swapped every other time (so neither always follows the other); returns their
    times as arrays in the order of ``runs``."""
    us = {name: [] for name in runs}
    order = list(runs)
    for rep in range(reps):
        for name in order if rep % 2 == 0 else order[::-1]:
            us[name].append(runs[name]())
    return [np.array(us[name]) for name in order]


def speedups(o, n) -> dict:
    """Old over new: the ratio of the best times and the median of the pairwise ratios."""
    return {"speedup_best": round(float(o.min() / n.min()), 3),
            "speedup_median_of_pairs": round(float(np.median(o / n)), 3)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new", nargs="?", default=ROOT)
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--worlds", type=int, default=256)
    ap.add_argument("--water", action="store_true")
    ap.add_argument("--level", type=float, default=0.5)
    ap.add_argument("--model", default=os.path.join(ROOT, "out", "dog", "dog.xml"))
    ap.add_argument("--posture", help="start every run from this posture of dog/postures.py (e.g. lie-right)")
    a = ap.parse_args(argv)
    path = DEFAULT_MODEL if a.water else a.model
    if not os.path.isfile(path):
        sys.exit(f"bench_ab: {path}: no such model file (dogevo export-mjcf out/dog writes the dog's)")
    with tempfile.TemporaryDirectory() as tmp:
        old, new = import_versions(a.old, a.new, tmp)
        with stdout_to_stderr():
            sims = {}
            for name, T in (("old", old), ("new", new)):
                model = T.load_mjcf(path)
                water = T.Water(level=a.level) if a.water else None
                sims[name] = (T.Simulator(model, a.worlds, iterations=10, water=water), model)
        model = sims["old"][1]
        u = controls(model, a.worlds, STEPS, model.timestep)
        q0 = None
        if a.posture:
            from dog.postures import posture_qpos
            q0 = np.tile(posture_qpos(model, a.posture), (a.worlds, 1))
        for sim, _ in sims.values():
            sim.set_ctrl(u[:, 0])
            sim.step(10)  # compile (or load) before timing

        def run(sim):
            sim.reset()
            if q0 is not None:
                sim.set_qpos(q0)
            c0 = time.process_time()
            for k in range(0, STEPS, 10):
                sim.set_ctrl(u[:, k])
                sim.step(10)
            sim.qpos()
            return (time.process_time() - c0) / (a.worlds * STEPS) * 1e6

        o, n = alternate({name: (lambda sim=sim: run(sim)) for name, (sim, _) in sims.items()}, a.reps)

    def summary(x):
        return {"best": round(float(x.min()), 2), "median": round(float(np.median(x)), 2)}

    print(json.dumps({"benchmark": "one-process A/B", "old": a.old, "new": a.new, "model": path,
                      "water": a.water, "posture": a.posture, "level": a.level if a.water else None,
                      "n_worlds": a.worlds, "reps": a.reps,
                      "old_us_per_dog_step": summary(o), "new_us_per_dog_step": summary(n), **speedups(o, n)},
                     indent=1))


if __name__ == "__main__":
    main()
