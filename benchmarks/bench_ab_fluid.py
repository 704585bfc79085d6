"""Two engine versions' fluid stage alone, in one process, alternated: their ratio on a busy machine.

bench_ab's way (both versions' ``tiphys`` packages imported side by side, one Taichi runtime) for
the fluid stage only: each version floats the dog (``--model``) at ``--level`` after 300 steps of
bench_core's controls, then a kernel calls that version's ``func_fluid`` ``--calls`` times per
world, alternated ``--reps`` times, at the scene's level and with the level moved to +10 m
(every body wholly wet) and -10 m (wholly dry). CPU time over all threads, in thread-µs per
world-call. OLD and NEW are git revisions or directories holding a ``tiphys`` package; NEW
defaults to the working tree. Prints JSON.

    python -m benchmarks.bench_ab_fluid OLD [NEW] [--reps 12] [--calls 10] [--level 0.2]
"""

import argparse
import importlib
import json
import os
import sys
import tempfile
import time

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import taichi as ti

from .bench_ab import ROOT, alternate, import_versions, speedups
from .bench_core import controls
from .bench_fluid import fluid_kernel


def floating(T, path, n_worlds, level):
    """Version T's simulator of the dog floating at ``level`` after 300 steps, its kernel and arguments."""
    fluid = importlib.import_module(T.__name__ + ".kernels.fluid")
    with stdout_to_stderr():
        model = T.load_mjcf(path)
    sim = T.Simulator(model, n_worlds, water=T.Water(level=level), iterations=10)
    u = controls(model, n_worlds, 300, model.timestep)
    for k in range(0, 300, 10):
        sim.set_ctrl(u[:, k])
        sim.step(10)
    m, s = sim._m, sim._s
    rows = m["fl"] if "fl" in m else m["body_fl"]  # the per-body rows' name before the seventeenth session
    args = (sim._spread, float(sim.timestep), m["body_i"], m["body_f"], s["world_f"], s["xpos"], s["xmat"],
            s["cvel"], m["tri"], m["body_tri"], rows, s["fluid_f"], s["xfrc_fluid"], s["subvol"], s["ncut"])
    return sim, fluid_kernel(fluid.func_fluid), args


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new", nargs="?", default=ROOT)
    ap.add_argument("--reps", type=int, default=12)
    ap.add_argument("--calls", type=int, default=10)
    ap.add_argument("--worlds", type=int, default=256)
    ap.add_argument("--level", type=float, default=0.2)
    ap.add_argument("--model", default=os.path.join(ROOT, "out", "dog", "dog.xml"))
    a = ap.parse_args(argv)
    if not os.path.isfile(a.model):
        sys.exit(f"bench_ab_fluid: {a.model}: no such model file (dogevo export-mjcf out/dog writes the dog's)")
    with tempfile.TemporaryDirectory() as tmp:
        old, new = import_versions(a.old, a.new, tmp)
        setups = {name: floating(T, a.model, a.worlds, a.level) for name, T in (("old", old), ("new", new))}
        out = {}

        def run(kernel, args):
            c0 = time.process_time()
            kernel(a.calls, *args)
            ti.sync()
            return (time.process_time() - c0) / (a.worlds * a.calls) * 1e6

        for level in (a.level, 10.0, -10.0):
            for sim, kernel, args in setups.values():
                sim.set_fluid_params(level=level)
                kernel(1, *args)  # compile (or load) before timing
                ti.sync()
            o, n = alternate({name: (lambda k=k, x=x: run(k, x)) for name, (_, k, x) in setups.items()}, a.reps)
            out[f"level {level:g}"] = {"old_best": round(float(o.min()), 2), "new_best": round(float(n.min()), 2),
                                       **speedups(o, n)}
    print(json.dumps({"benchmark": "one-process A/B of the fluid stage", "old": a.old, "new": a.new,
                      "model": a.model, "n_worlds": a.worlds, "thread_us_per_world_call": out}, indent=1))


if __name__ == "__main__":
    main()
