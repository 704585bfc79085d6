"""Where a land step's time goes, by switching stages off at run time (no recompilation).

The report's dog (or ``--model``), 256 worlds, the dog's evolution setting (10 PGS iterations, 2
symplectic sweeps), the same open-loop controls as bench_core; then the same with one thing changed
at a time. Prints JSON: dog-steps/s per configuration and the microseconds per dog-step (on all
threads together) that each stage costs, as differences from the full step. Every configuration is
measured ``--repeat`` times interleaved, and the best is kept, because the machine is shared.
``--clock cpu`` times the CPU seconds of all threads (``time.process_time``) instead of the wall
clock: the rates are then dog-steps per CPU-second and the savings thread-microseconds, comparable
with bench_stages. It leaves out the time a shared machine's neighbours take, not their
contention for the cores and caches: on 2026-12-18 here two cpu-clock runs gave the full step
20.0 and 22.4 thread-µs and "PGS iterations 1" -0.7 and +3.3 µs, as noisy as the wall clock's
(1 iteration slower than 10, self-collision 7.4 µs). Compare configurations within one run only.

    python -m benchmarks.bench_profile [--worlds 256] [--steps 600] [--repeat 3] [--clock wall|cpu] [--model FILE]
"""

from __future__ import annotations

import argparse
import json
import time

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import tiphys

from .bench_core import bench_tiphys

CONFIGS = {  # name -> (solver options, world params)
    "full (10 PGS iterations, 2 sweeps, self-collision)": ({"iterations": 10, "sweeps": 2}, {}),
    "PGS iterations 1": ({"iterations": 1, "sweeps": 2}, {}),
    "symplectic sweeps 1": ({"iterations": 10, "sweeps": 1}, {}),
    "no self-collision": ({"iterations": 10, "sweeps": 2}, {"self_collision": 0}),
    "no joint limits": ({"iterations": 10, "sweeps": 2}, {"limits": 0}),
    "no ground (no contacts)": ({"iterations": 10, "sweeps": 2}, "no-ground"),
}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=256)
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--clock", choices=["wall", "cpu"], default="wall")
    ap.add_argument("--model", help="an MJCF file (default: the report's dog, exported)")
    a = ap.parse_args(argv)
    clock = time.process_time if a.clock == "cpu" else time.perf_counter
    with stdout_to_stderr():
        tiphys.init("cpu", threads=a.threads)
    if a.model:
        model, bare = tiphys.load_mjcf(a.model), None
    else:
        import warnings

        from dog.build import build_dog

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model, bare = build_dog(ground=True), build_dog(ground=False)
    best = {k: 0.0 for k in CONFIGS}
    for _ in range(a.repeat):
        for name, (solver, params) in CONFIGS.items():
            if params == "no-ground":
                if bare is None:
                    continue
                best[name] = max(best[name], bench_tiphys(bare, a.worlds, a.steps, solver=solver, clock=clock)[0])
            else:
                best[name] = max(best[name], bench_tiphys(model, a.worlds, a.steps, solver=solver,
                                                          world_params=params, clock=clock)[0])
    full = best[next(iter(CONFIGS))]
    per_thread = 1 if a.clock == "cpu" else a.threads  # CPU-second rates already sum the threads
    rate = "dog_steps_per_cpu_s" if a.clock == "cpu" else "dog_steps_per_s"
    out = {"benchmark": "where a land step's time goes", "n_worlds": a.worlds, "threads": a.threads,
           "clock": a.clock,
           "results": [{"config": k, rate: round(v),
                        "us_per_dog_step_saved": round(per_thread * 1e6 * (1 / full - 1 / v), 2) if v else None}
                       for k, v in best.items()]}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
