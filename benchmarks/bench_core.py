"""Land benchmark: the 15-body, 22-hinge quadruped in tiphys and in MuJoCo, same file, same controls.

Prints one JSON object: dog-steps per second for tiphys at several n_worlds, for MuJoCo's
``rollout`` with the same number of threads, and their ratio at each size.

    python -m benchmarks.bench_core [--worlds 1,64,256,1024] [--steps 500] [--threads 2] [--model FILE]
                                    [--iterations N] [--rounds R] [--stages]

``--iterations`` sets tiphys's PGS iterations (default: the engine's 30; the dog evolves with 10,
dog.worlds.DOG_SOLVER); MuJoCo keeps the file's solver settings. ``--rounds R`` alternates the two
engines R times at each size (on a shared machine one pair of runs can be 40% off): the rates are
then each engine's best, the ratio theirs, and ``ratio_median_of_rounds`` the median of the R
same-round ratios. ``--stages`` also times the step as one kernel per stage (tiphys/stages.py,
what Vulkan runs; elsewhere the fused kernel is the default): ``tiphys_stages_steps_per_s`` and
``ratio_stages_over_default``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import tiphys

DEFAULT_MODEL = os.path.join(os.path.dirname(tiphys.__file__), "assets", "quadruped.xml")


def controls(model, n_worlds, n_steps, dt):
    """The same open-loop controls for both engines: a slow sinusoid around zero on every servo."""
    t = np.arange(n_steps) * dt
    phase = np.linspace(0, np.pi, model.nu)
    u = 0.2 * np.sin(2 * np.pi * 1.5 * t[:, None] + phase[None, :])
    return np.broadcast_to(u, (n_worlds, n_steps, model.nu))


def bench_tiphys(path, n_worlds, n_steps, chunk=10, iterations=None, solver=None, world_params=None,
                 clock=time.perf_counter, stages=None):
    """tiphys dog-steps/s and failed worlds: ``path`` an MJCF file or a tiphys.Model; ``solver``
    SolverOptions fields (``iterations`` is one), ``world_params`` for Simulator.set_world_params;
    ``clock`` times it (time.process_time: CPU seconds of all threads);
    ``stages`` as Simulator's."""
    model = tiphys.load_mjcf(path) if isinstance(path, str) else path
    solver = {**({} if iterations is None else {"iterations": iterations}), **(solver or {})}
    sim = tiphys.Simulator(model, n_worlds, stages=stages, **solver)
    if world_params:
        sim.set_world_params(**world_params)  # kept by reset
    u = controls(model, n_worlds, n_steps, model.timestep)
    sim.set_ctrl(u[:, 0])
    sim.step(chunk)  # compile and warm up
    sim.reset()
    t0 = clock()
    for k in range(0, n_steps, chunk):
        sim.set_ctrl(u[:, k])
        sim.step(chunk)
    sim.qpos()  # synchronise
    dt = clock() - t0
    return n_worlds * n_steps / dt, int(sim.failed().sum())


def bench_mujoco(path, n_worlds, n_steps, threads, chunk=10, xml=None, integrator=None):
    """MuJoCo's rollout on ``threads`` threads: the file at ``path`` (or the ``xml`` string)."""
    import mujoco
    from mujoco import rollout

    mm = mujoco.MjModel.from_xml_string(xml) if xml is not None else mujoco.MjModel.from_xml_path(path)
    if integrator is not None:
        mm.opt.integrator = integrator
    datas = [mujoco.MjData(mm) for _ in range(threads)]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros((n_worlds, mujoco.mj_stateSize(mm, spec)))
    mujoco.mj_getState(mm, datas[0], state0[0], spec)
    state0[:] = state0[0]
    # controls held for ``chunk`` steps, as tiphys gets them
    u = np.repeat(controls(mm, n_worlds, n_steps, mm.opt.timestep)[:, ::chunk], chunk, axis=1)[:, :n_steps]
    u = np.ascontiguousarray(u)
    rollout.rollout(mm, datas, state0, u[:, :chunk], nstep=chunk)
    t0 = time.perf_counter()
    rollout.rollout(mm, datas, state0, u, nstep=n_steps)
    return n_worlds * n_steps / (time.perf_counter() - t0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default="1,64,256,1024")
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--arch", default="cpu")
    ap.add_argument("--model", default=DEFAULT_MODEL)
    ap.add_argument("--iterations", type=int, default=None, help="tiphys PGS iterations (default: the engine's)")
    ap.add_argument("--rounds", type=int, default=1, help="alternate the two engines this many times")
    ap.add_argument("--stages", action="store_true", help="also time the step as one kernel per stage")
    a = ap.parse_args(argv)
    with stdout_to_stderr():
        arch = tiphys.init(a.arch, threads=a.threads)
    out = {"benchmark": "land quadruped", "model": os.path.basename(a.model), "arch": arch,
           "threads": a.threads, "steps": a.steps, "tiphys_iterations": a.iterations, "rounds": a.rounds,
           "results": []}
    for n in (int(x) for x in a.worlds.split(",")):
        tps, mjs, sts = [], [], []
        for _ in range(max(a.rounds, 1)):
            tp, failed = bench_tiphys(a.model, n, a.steps, iterations=a.iterations)
            tps.append(tp)
            if a.stages:
                sts.append(bench_tiphys(a.model, n, a.steps, iterations=a.iterations, stages=True)[0])
            try:
                mjs.append(bench_mujoco(a.model, n, a.steps, a.threads))
            except ImportError:
                pass
        tp, mj = max(tps), max(mjs) if mjs else None
        row = {"n_worlds": n, "tiphys_steps_per_s": round(tp), "tiphys_failed": failed,
               "mujoco_steps_per_s": None if mj is None else round(mj),
               "ratio_tiphys_over_mujoco": None if mj is None else round(tp / mj, 3)}
        if sts:
            row["tiphys_stages_steps_per_s"] = round(max(sts))
            row["ratio_stages_over_default"] = round(max(sts) / tp, 3)
        if mj is not None and a.rounds > 1:
            row["ratio_median_of_rounds"] = round(float(np.median(np.array(tps) / np.array(mjs))), 3)
        out["results"].append(row)
        print(json.dumps(row), file=sys.stderr)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
