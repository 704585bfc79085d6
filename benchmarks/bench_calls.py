"""What one call of the Simulator's Python API costs on a small batch, fast paths on and off.

A few worlds driven from Python (a replay, ``dogevo eval``, a user's own controller: ``set_ctrl``,
``step``, ``qpos`` every control period) pay per call, not per dog-step. This times each call
on the report's dog (``--worlds`` worlds, the evolution's 10 PGS iterations), alternating the
fast paths (a bound launch whose one context holds the arrays' addresses, numpy views of the
arrays: tiphys.runtime.launch, tiphys.runtime.hostmem) with Taichi's own calls (``launch._DISABLED``) ``--pairs``
times in one process. Prints JSON: per call, the best µs of each and their ratio, and a control
period (set_ctrl, step(10), qpos) as steps per second.

    python -m benchmarks.bench_calls [--worlds 1] [--pairs 3] [--calls 300] [--threads 2] [--model FILE]
"""

import argparse
import json
import time

import numpy as np

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import tiphys


def per_call_us(f, calls):
    t0 = time.perf_counter()
    for _ in range(calls):
        f()
    return (time.perf_counter() - t0) / calls * 1e6


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=1)
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--calls", type=int, default=300)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--model", default=None, help="an MJCF file (default: the report's dog)")
    a = ap.parse_args(argv)
    with stdout_to_stderr():
        tiphys.init("cpu", threads=a.threads)
    import tiphys.runtime.launch as launch
    from dog.build import build_dog

    model = tiphys.load_mjcf(a.model) if a.model else build_dog()
    sim = tiphys.Simulator(model, a.worlds, iterations=10)
    u = 0.2 * np.sin(np.arange(model.nu))[None].repeat(a.worlds, 0)

    def period():
        sim.set_ctrl(u)
        sim.step(10)
        sim.qpos()

    calls = {"set_ctrl": lambda: sim.set_ctrl(u), "step(0)": lambda: sim.step(0), "step(10)": lambda: sim.step(10),
             "qpos": sim.qpos, "period": period}
    best = {(k, mode): float("inf") for k in calls for mode in ("fast", "taichi")}
    for _ in range(a.pairs):
        for mode in ("fast", "taichi"):
            launch._DISABLED = mode == "taichi"
            sim._step_launch = None  # bind again (or not) in this mode
            period()
            for k, f in calls.items():
                best[k, mode] = min(best[k, mode], per_call_us(f, a.calls))
    launch._DISABLED = False
    out = {"benchmark": "simulator calls", "worlds": a.worlds, "threads": a.threads, "calls": {}}
    for k in calls:
        fast, plain = best[k, "fast"], best[k, "taichi"]
        out["calls"][k] = {"fast_us": round(fast, 1), "taichi_us": round(plain, 1), "speedup": round(plain / fast, 2)}
    out["period_dog_steps_per_s"] = {m: round(a.worlds * 10 / best["period", m] * 1e6)
                                     for m in ("fast", "taichi")}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
