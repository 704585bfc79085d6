"""Land step rate per CPU-second: the number to compare two engine versions on a shared machine.

bench_core's tiphys run (its controls, 10-step chunks; here the dog's 10 PGS iterations by
default) timed by the process's CPU time over all threads instead of the wall clock. A neighbour
taking the cores lowers the wall-clock rate but not (much) the CPU-time one, so two commits
alternated with this give their ratio even when bench_core's absolute numbers (and MuJoCo's)
swing. Prints JSON with the best of ``--repeat`` runs.

    python -m benchmarks.bench_cputime [--worlds 256] [--steps 1000] [--repeat 3] [--model FILE]
"""

from __future__ import annotations

import argparse
import json
import time

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import tiphys

from .bench_core import DEFAULT_MODEL, bench_tiphys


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
    runs = [bench_tiphys(model, a.worlds, a.steps, iterations=a.iterations, clock=time.process_time)
            for _ in range(a.repeat)]
    print(json.dumps({"benchmark": "land step per CPU-second", "model": a.model, "n_worlds": a.worlds,
                      "steps": a.steps, "iterations": a.iterations,
                      "dog_steps_per_cpu_s": round(max(r for r, _ in runs)), "failed": runs[0][1]}, indent=1))


if __name__ == "__main__":
    main()
