"""Compile the test suite's kernels into Taichi's offline cache first, a process per CPU at once.

    python -m tests.precompile && pytest -q

On a fresh machine the suite otherwise compiles its step kernels one after another inside pytest,
and its child interpreters (the command line, the examples, the determinism and precision
checks) compile them again, since Taichi writes its cache only when a process ends: `.ci/run`
took 15.6 min on a fresh 2-core machine (5.5 min warm), and 10.1 min with this run first. The
step kernel is compiled per compile configuration and template, and the suite uses six: land and
water at the default thread count, land at one thread (the determinism test, Ray workers), land
in f64 (the precision test), land with one world per loop iteration (the GPU's loop shape, on
the CPU), and water without fast math, fused and as the stage kernels Vulkan runs. Tests that
could use any of these do (``reproduce --part`` runs at the machine's thread count, the broad-
phase test calls detection alone): each other variant costs a fresh machine one to two and a
half more minutes of a core. With a warm cache each job only loads its kernels (a few seconds).
"""

import os
import sys
import time

from evolution.precompile import Job, evaluation_job, run_jobs
from tests.tiphys.test_backends import scenario_code

JOBS = [  # the longest first: two cores finish six jobs soonest that way
    Job("water cpu f32 without fast math, fused and in stages (tests/tiphys/test_stages.py)",
        "from tests.tiphys import stages_scene; stages_scene.main()"),
    evaluation_job("water"),
    evaluation_job("land"),
    evaluation_job("land", threads=1),
    Job("land cpu f32, one world per iteration (tests/tiphys/test_backends.py)",
        scenario_code("cpu", "f32", "spread=1, lanes=1")),
    Job("land cpu f64 (tests/tiphys/test_backends.py)", scenario_code("cpu", "f64")),
]


def main() -> int:
    t0 = time.perf_counter()

    def progress(done, total, name):
        print(f"[{time.perf_counter() - t0:5.0f} s] precompile {done}/{total}: {name}", file=sys.stderr, flush=True)

    try:
        run_jobs(JOBS, os.cpu_count() or 1, progress)
    except RuntimeError as e:
        print(e, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
