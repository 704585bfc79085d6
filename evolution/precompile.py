"""Compile the kernels ahead of time, several processes at once, into Taichi's offline cache.

Taichi compiles a kernel the first time a process launches it, serially (the step kernel takes a
minute or more on a 2-core machine), and keeps the result in its offline cache, keyed by the
kernel's IR and by the compile configuration, which includes the precision and the CPU thread
count: a Ray worker started with ``--ray-threads 1`` compiles its own copy. The cache is written
only when a process ends cleanly, so processes started before that compile again. ``dogevo
compile`` therefore runs one fresh interpreter per job, ``--jobs`` at a time: each builds a
one-individual evaluator of a task in that medium and runs a 0.1 s episode, which launches every
kernel an evolution's evaluation uses (the step with or without water, the controller, the
sensors, the fitness), and exits cleanly.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# the task whose evaluator a job of each medium builds
MEDIUM_TASK = {"land": "stand-up", "water": "swim"}


@dataclass(frozen=True)
class Job:
    """One fresh interpreter: ``code`` (Python source) run from ``cwd``."""

    name: str
    code: str
    cwd: str = ROOT


def evaluation_job(medium: str, arch: str = "cpu", precision: str = "f32", threads: int | None = None) -> Job:
    """The kernels of an evolution's evaluation in ``medium`` ("land" or "water"), compiled for
    ``arch``, ``precision`` and ``threads`` (None: all cores, as ``dogevo evolve``)."""
    if medium not in MEDIUM_TASK:
        raise ValueError(f"precompile: medium must be one of {', '.join(MEDIUM_TASK)}, not {medium!r}")
    if threads is not None and threads < 1:
        raise ValueError(f"precompile: threads must be at least 1, not {threads}")
    code = f"""
import dataclasses
import numpy as np
import tiphys
tiphys.init({arch!r}, precision={precision!r}, threads={threads!r})
from evolution.evaluate import Evaluator
from evolution.tasks import get_task
task = get_task({MEDIUM_TASK[medium]!r})
task = dataclasses.replace(task, duration_s=0.1)
ev = Evaluator(task, 1, conditions=task.train[:1])
fit = ev.evaluate(np.zeros((1, ev.spec.genome_length)))
assert np.isfinite(fit).all(), fit
"""
    label = f"{medium} {arch} {precision}" + ("" if threads is None else f" threads={threads}")
    return Job(label, code)


def run_jobs(jobs: list[Job], parallel: int = 2, progress=None, timeout_s: float = 1800.0) -> list[dict]:
    """Run ``jobs`` in fresh interpreters, at most ``parallel`` at once; returns one
    ``{"job", "seconds"}`` per job in the given order. ``progress(done, total, finished_name)``
    is called as each ends. A job that fails or outlives ``timeout_s`` raises RuntimeError with
    its name and its last line of stderr (the others are stopped)."""
    pending = list(enumerate(jobs))
    running: dict[int, tuple[subprocess.Popen, float, object]] = {}
    seconds: dict[int, float] = {}
    try:
        while pending or running:
            while pending and len(running) < max(1, parallel):
                i, job = pending.pop(0)
                errf = tempfile.TemporaryFile("w+")  # a file, not a pipe: a full pipe would stall the child
                p = subprocess.Popen([sys.executable, "-c", job.code], cwd=job.cwd, stdout=subprocess.DEVNULL,
                                     stderr=errf, text=True)
                running[i] = (p, time.perf_counter(), errf)
            time.sleep(0.2)
            for i, (p, t0, errf) in list(running.items()):
                waited = time.perf_counter() - t0
                if p.poll() is None and waited < timeout_s:
                    continue
                if p.returncode is None:  # timed out: the finally below stops it
                    raise RuntimeError(f"precompile: {jobs[i].name}: still running after {timeout_s:.0f} s")
                del running[i]
                errf.seek(0)
                err = errf.read()
                errf.close()
                if p.returncode != 0:
                    last = err.strip().splitlines()[-1] if err.strip() else f"exit status {p.returncode}"
                    raise RuntimeError(f"precompile: {jobs[i].name}: {last}")
                seconds[i] = waited
                if progress is not None:
                    progress(len(seconds), len(jobs), jobs[i].name)
    finally:
        for p, _, errf in running.values():
            p.kill()
            p.wait()
            errf.close()
    return [{"job": job.name, "seconds": round(seconds[i], 1)} for i, job in enumerate(jobs)]
