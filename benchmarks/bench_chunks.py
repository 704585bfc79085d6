"""What a launch costs beyond its steps: the same steps in launches of 1 to ``--steps`` steps each.

The report's dog (or ``--model``), ``--worlds`` worlds from the same reset, the controls held
(so every chunking computes the same trajectories), CPU time of all threads (``--threads``, 1 by
default: no idle threads, no neighbours' time), best of ``--repeat``. Prints JSON: thread-µs per
dog-step for each chunk, and the cost per launch and world fitted over the chunks (a least-squares
line through the total CPU time against the number of launches). An evolution launches the step
every control period (10 steps for the dog), so this is its share of an evaluation.

    python -m benchmarks.bench_chunks [--worlds 256] [--steps 600] [--chunks 1,5,10,30,100,600]
                                      [--repeat 3] [--threads 1] [--model FILE]
"""

import argparse
import json
import time

import numpy as np

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import tiphys


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=256)
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--chunks", default="1,5,10,30,100,600")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--model", help="an MJCF file (default: the report's dog)")
    a = ap.parse_args(argv)
    with stdout_to_stderr():
        tiphys.init("cpu", threads=a.threads)
    if a.model:
        model = tiphys.load_mjcf(a.model)
    else:
        from dog.build import build_dog

        model = build_dog(ground=True)
    chunks = [int(c) for c in a.chunks.split(",")]
    if any(c < 1 or a.steps % c for c in chunks):
        raise SystemExit(f"bench_chunks: every chunk must divide --steps {a.steps}: {a.chunks}")
    sim = tiphys.Simulator(model, a.worlds, iterations=10)
    sim.set_ctrl(np.full(model.nu, 0.1))
    sim.step(10)  # compile and warm up
    best = {c: np.inf for c in chunks}
    for _ in range(a.repeat):
        for c in chunks:
            sim.reset()  # keeps the controls: the same trajectories for every chunk
            t0 = time.process_time()
            for _ in range(a.steps // c):
                sim.step(c)
            sim.qpos()
            best[c] = min(best[c], time.process_time() - t0)
    launches = np.array([a.steps // c for c in chunks], float)
    cpu = np.array([best[c] for c in chunks])
    slope, intercept = np.polyfit(launches, cpu, 1)
    out = {"benchmark": "cost per launch", "n_worlds": a.worlds, "steps": a.steps, "threads": a.threads,
           "thread_us_per_dog_step": {str(c): round(1e6 * best[c] / (a.worlds * a.steps), 2) for c in chunks},
           "us_per_launch_and_world": round(1e6 * slope / a.worlds, 2),
           "us_per_dog_step_without_launches": round(1e6 * intercept / (a.worlds * a.steps), 2)}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
