"""Compile the test suite's kernels into Taichi's offline cache first, a process per CPU at once.

    python -m tests.precompile && pytest -q

On a fresh machine the suite otherwise compiles its step kernels one after another inside pytest,
and its child interpreters (the command line, the examples, the determinism and precision
checks) compile them again, since Taichi writes its cache only when a process ends: `.ci/run`
took 15.6 min on a fresh 2-core machine (5.5 min warm), and 10.1 min with this run first. The
step kernel is compiled per compile configuration and template, and the suite uses seven: land
and water at the default thread count and at one thread (Ray workers, ``dogevo reproduce --part``,
the determinism test), land in f64 (the precision test), land with one world per loop iteration
(the GPU's loop shape, on the CPU) and land with more than 32 geoms (the broad-phase test). With
a warm cache each job only loads its kernels (a few seconds).
"""

import os
import sys
import time

from evolution.precompile import Job, evaluation_job, run_jobs
from tests.tiphys.test_backends import scenario_code

JOBS = [
    evaluation_job("water"),
    evaluation_job("water", threads=1),
    evaluation_job("land"),
    evaluation_job("land", threads=1),
    Job("land cpu f64 (tests/tiphys/test_backends.py)", scenario_code("cpu", "f64")),
    Job("land cpu f32, one world per iteration (tests/tiphys/test_backends.py)",
        scenario_code("cpu", "f32", "spread=1, lanes=1")),
    Job("land cpu f32, 64 geoms (tests/tiphys/test_contact.py)",
        "import tiphys; tiphys.init('cpu'); "
        "from tests.tiphys.test_contact import test_broad_phase_beyond_32_geoms as t; t()"),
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
