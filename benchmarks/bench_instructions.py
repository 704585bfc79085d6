"""Instructions each stage of a land step executes, counted by callgrind: a profile without noise.

This machine's speed moves by up to 1.4x from one minute to the next, so a timed profile
(bench_stages) is blurred. Valgrind's callgrind counts the instructions the CPU would execute
instead, the same within 0.3% from run to run, and simulates its caches (level-1 instruction and data misses).
Here a native process steps the model with bench_core's controls and saves the state; then a
process under callgrind, with its counting off except around each timed launch, runs bench_stages'
kernel for every stage on that state and the real step kernel, dumping the counts after each.
Printed, per dog-step: instructions (less those of the kernel with no stage), level-1 misses, and
the step's own total for comparison with the stages' sum (which, as in bench_stages, understates
the rows, the detection and PGS: the frozen state's warm starts are converged). One thread; valgrind must be installed.
Loading a kernel under callgrind is slow (LLVM's code generation interpreted): 1-9 minutes in all
here. Prints JSON.

    python -m benchmarks.bench_instructions [--worlds 64] [--reps 10] [--model FILE] [--posture lie-right]

``--posture lie-right``: the state after the warm-up steps from that posture of dog/postures.py
(the stand-up task's lying start: about 10 contacts per dog, against the walking scene's 4).
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import taichi as ti

    import tiphys

from tiphys import hostmem

from .bench_stages import STAGES, kernel_stage, simulator, stage_args, walking_state

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOG = os.path.join(ROOT, "out", "dog", "dog.xml")
EVENTS = ("Ir", "I1mr", "D1mr", "D1mw")


def prepare(a, state_file: str) -> float:
    """Natively: step the model ``a.warmup`` steps (from ``a.posture`` if given) and save every state
    array to ``state_file``; returns the mean number of contacts per world."""
    tiphys.init("cpu", threads=1)
    sim = walking_state(a.model, a.worlds, a.warmup, a.posture)
    np.savez(state_file, **{k: hostmem.to_numpy(v) for k, v in sim._s.items()})
    return float(sim._get("ncon").mean())


def counted(pid: str, name: str, run) -> None:
    """Run ``run()`` with callgrind counting, then dump its counts under ``name``."""
    subprocess.run(["callgrind_control", "-i", "on", pid], capture_output=True, check=True)
    run()
    ti.sync()
    subprocess.run(["callgrind_control", "-i", "off", pid], capture_output=True, check=True)
    subprocess.run(["callgrind_control", "-d", name, pid], capture_output=True, check=True)


def child(a, state_file: str) -> None:
    """Under callgrind: every stage ``a.reps`` times, then ``a.reps`` steps, each from the saved state."""
    tiphys.init("cpu", threads=1)
    sim = simulator(a.model, a.worlds)
    saved = dict(np.load(state_file))

    def restore():
        for k, v in sim._s.items():
            hostmem.from_numpy(v, saved[k])

    restore()
    args = stage_args(sim)
    pid = str(os.getpid())
    for i in range(len(STAGES)):
        kernel_stage(i, 1, *args)  # load, and settle the state the stage leaves
        ti.sync()
        counted(pid, f"stage{i}", lambda i=i: kernel_stage(i, a.reps, *args))
    restore()  # (the Simulator loaded the step kernel when it was built)
    counted(pid, "step", lambda: sim.step(a.reps))


def read_dumps(out_dir: str) -> dict:
    """{dump name: {event: count}} from callgrind's dump files in ``out_dir``."""
    counts = {}
    for path in glob.glob(os.path.join(out_dir, "cg.out*")):
        name, events, totals = None, None, None
        with open(path, encoding="utf-8", errors="replace") as f:
            for line in f:
                if line.startswith("desc: Trigger:"):  # "desc: Trigger: dump NAME" after callgrind_control -d NAME
                    name = line.split(":", 2)[-1].strip().removeprefix("dump ")
                elif line.startswith("events:"):
                    events = line.split()[1:]
                elif line.startswith(("summary:", "totals:")):
                    totals = [int(x) for x in line.split()[1:]]
        if name and events and totals:
            counts[name] = dict(zip(events, totals))
    return counts


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=64)
    ap.add_argument("--reps", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=300, help="steps of bench_core's controls before counting")
    ap.add_argument("--model", default=DOG)
    ap.add_argument("--posture", help="start the warm-up from this posture of dog/postures.py (e.g. lie-right)")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child:
        child(a, os.path.join(a.child, "state.npz"))
        return
    if not os.path.isfile(a.model):
        sys.exit(f"bench_instructions: {a.model}: no such model file (dogevo export-mjcf out/dog writes the dog's)")
    if not (shutil.which("valgrind") and shutil.which("callgrind_control")):
        sys.exit("bench_instructions: valgrind (with callgrind_control) is not installed")
    with tempfile.TemporaryDirectory() as tmp:
        with stdout_to_stderr():
            contacts = prepare(a, os.path.join(tmp, "state.npz"))
        cmd = ["valgrind", "--tool=callgrind", "--instr-atstart=no", "--cache-sim=yes",
               f"--callgrind-out-file={os.path.join(tmp, 'cg.out')}", sys.executable, "-m",
               "benchmarks.bench_instructions", "--child", tmp, "--worlds", str(a.worlds), "--reps", str(a.reps),
               "--model", a.model]
        r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"bench_instructions: the run under callgrind failed: {r.stderr.strip().splitlines()[-1:]}")
        counts = read_dumps(tmp)
    per = a.worlds * a.reps

    def per_step(c):
        return {e: round(c.get(e, 0) / per, 1) for e in EVENTS}

    base = counts.get("stage0", {})
    stages = {}
    for i, name in enumerate(STAGES[1:], start=1):
        c = counts.get(f"stage{i}")
        if c is not None:
            stages[name] = per_step({e: c.get(e, 0) - base.get(e, 0) for e in EVENTS})
    out = {"benchmark": "instructions per dog-step, by stage (callgrind)", "model": a.model, "posture": a.posture,
           "n_worlds": a.worlds, "reps": a.reps, "mean_contacts": round(contacts, 2),
           "baseline_per_world_call": per_step(base), "stages": stages}
    if "step" in counts:
        out["step"] = per_step(counts["step"])
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
