"""Commands about the engine and the dog: demo, export-mjcf, cpg, tasks, backends, compile."""


from __future__ import annotations

import json
import os
import sys
import time

import numpy as np

from evolution.files import atomic_write_text


def cmd_demo(a) -> int:
    """Drop the report's dog (or your MJCF model) in several worlds at once and report what happened."""
    import warnings

    import tiphys

    arch = tiphys.init(a.arch)
    if a.model:
        path, model = a.model, tiphys.load_mjcf(a.model)
    else:
        from dog.build import build_dog

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            path, model = "the report's dog", build_dog()
    W = a.worlds
    sim = tiphys.Simulator(model, W)
    if "stand" in model.keyframes:
        sim.set_keyframe("stand")
    friction = np.linspace(1.0, 0.05, W) if W > 1 else np.ones(1)
    sim.set_world_params(friction=friction)
    free = [j for j in range(model.njnt) if model.jnt_type[j] == 0]
    q = sim.qpos()
    if free:
        q[:, model.jnt_qposadr[free[0]] + 2] += a.drop  # start above the ground
    sim.set_qpos(q)
    t = np.arange(round(a.seconds / model.timestep)) * model.timestep
    ctrl0 = sim.ctrl()
    chunk = 10
    start = sim.body_com()[:, 1].copy()
    sim.compile()
    t0 = time.perf_counter()
    for k in range(0, len(t), chunk):
        if model.nu:
            # a rhythm on the servos around the start pose: every actuator gets a phase-shifted sinusoid
            phase = np.linspace(0, 2 * np.pi, model.nu, endpoint=False)
            sim.set_ctrl(ctrl0 + a.amplitude * np.sin(2 * np.pi * 2.0 * t[k] + phase))
        sim.step(chunk)
    wall = time.perf_counter() - t0
    end = sim.body_com()[:, 1]
    rows = []
    for w in range(W):
        rows.append({"world": w, "ground_friction_scale": round(float(friction[w]), 3),
                     "root_height_m": round(float(end[w, 2]), 4),
                     "root_travel_m": round(float(np.linalg.norm(end[w, :2] - start[w, :2])), 4),
                     "contacts": int(sim.ncon()[w]), "failed": bool(sim.failed()[w])})
    summary = {"model": path, "arch": arch, "n_worlds": W, "simulated_s": round(sim.time, 4),
               "wall_s": round(wall, 3), "steps_per_s": round(W * len(t) / wall), "worlds": rows}
    print(f"{os.path.basename(path)}: {W} worlds x {sim.time:.2f} s simulated in {wall:.2f} s "
          f"({summary['steps_per_s']} world-steps/s on {arch})")
    print(f"{'world':>5} {'friction':>8} {'height m':>9} {'travel m':>9} {'contacts':>8}")
    for r in rows:
        print(f"{r['world']:>5} {r['ground_friction_scale']:>8} {r['root_height_m']:>9} {r['root_travel_m']:>9} "
              f"{r['contacts']:>8}{'  FAILED' if r['failed'] else ''}")
    up = [r["world"] for r in rows if r["root_height_m"] > 0.5 * float(start[r["world"], 2])]
    print(f"still standing (root above half its start height): worlds {up}")
    if a.out:
        atomic_write_text(a.out, json.dumps(summary, indent=1))
        print(f"wrote {a.out}")
    return 0


def cmd_export_mjcf(a) -> int:
    """Write the report's dog as DIR/dog.xml (loads in tiphys and in MuJoCo), with posture keyframes."""
    import warnings

    from dog.build import build_dog
    from tiphys.mjcf_export import save_mjcf

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = build_dog(ground=not a.no_ground)
    path = save_mjcf(model, a.dir, "dog")
    print(f"wrote {path}: {model.nbody - 1} bodies, {model.nu} servos, {model.total_mass:.3f} kg, "
          f"keyframes {', '.join(model.keyframes)}")
    return 0


def cmd_cpg(a) -> int:
    """Run the four coupled Hopf oscillators free and write t, x, y (LF, RF, LH, RH) to an NPZ file."""
    from dog.cpg import phase_lags, run_free

    if a.duration <= 0 or a.mu <= 0 or a.omega_stance <= 0 or a.omega_swing <= 0:
        raise ValueError("duration, mu, omega-stance and omega-swing must be positive")
    t, x, y = run_free(a.gait, a.duration, a.dt, a.mu, a.omega_stance, a.omega_swing, a.coupling)
    out = a.out if a.out.endswith(".npz") else a.out + ".npz"
    tmp = out[:-4] + f".tmp{os.getpid()}.npz"
    np.savez(tmp, t=t, x=x, y=y, mu=a.mu, omega_stance=a.omega_stance, omega_swing=a.omega_swing, gait=a.gait)
    os.replace(tmp, out)
    if a.duration >= 4.0:
        lags, period = phase_lags(t, y)
        print(f"{a.gait}: period {period:.3f} s, phase of LF RF LH RH = "
              + " ".join(f"{360 * v:.0f}" for v in lags) + " deg")
    print(f"wrote {out}")
    return 0


def cmd_tasks(a) -> int:
    """List the tasks, each with its creature: the dog's, then the other creatures'."""
    from creatures.tasks import TASKS as CREATURE_TASKS
    from evolution.tasks import TASKS

    rows = [(t.name, "dog", t.env, t.fitness, t.duration_s, t.summary) for t in TASKS.values()]
    rows += [(t.name, t.creature, t.env, "", t.duration_s, t.summary) for t in CREATURE_TASKS.values()]
    width = max(len(r[0]) for r in rows)
    print(f"{'task':<{width}}  {'creature':<10} {'world':<5} {'F':<3} {'episode':>7}  summary")
    for name, creature, env, fitness, duration, summary in rows:
        print(f"{name:<{width}}  {creature:<10} {env:<5} {fitness:<3} {duration:>5.0f} s  {summary}")
    return 0


def cmd_backends(a) -> int:
    """Which backend --arch gpu (or --arch) would run on here, and the GPUs found: CUDA's, Vulkan's."""
    import warnings

    import tiphys
    from evolution.quiet import stdout_to_stderr
    from tiphys.runtime import backend, llvm_options

    rep = backend.devices_report(gpu=a.arch != "vulkan")
    with warnings.catch_warnings(record=True) as caught, stdout_to_stderr():  # Taichi's banner: not on stdout
        warnings.simplefilter("always")
        try:
            rep["runs_on"], rep["why"] = tiphys.init(a.arch), None
        except RuntimeError as e:
            rep["runs_on"], rep["why"] = None, str(e)
    rep["arch"] = a.arch
    rep["llvm_options"] = {"in_effect": list(llvm_options.in_effect()), "why_not": llvm_options.why_not()}
    if rep["why"] is None:
        rep["why"] = next((str(w.message) for w in caught if "backend available" in str(w.message)), None)
    if a.json:
        print(json.dumps(rep, indent=1))
        return 0 if rep["runs_on"] else 2
    print(f"CUDA: {'driver found' if rep['cuda']['driver'] else 'no driver'}; "
          f"devices: {', '.join(rep['cuda']['devices']) or 'none'}")
    vk = rep["vulkan"]
    print(f"Vulkan: {'loader found' if vk['loader'] else 'no loader'}; devices: {len(vk['devices']) or 'none'}")
    for d in vk["devices"]:
        mark = "  <- Taichi's choice" if d["taichi_would_use"] else ""
        print(f"  {d['index']}: {d['name']} ({d['kind']}), {d['storage_buffers']} storage buffers per kernel{mark}")
        if d["problem"]:
            print(f"     passed over: {d['problem']}")
    print(f"a step binds at most {rep['step_kernel_storage_buffers']} storage buffers to one kernel on Vulkan")
    if rep["runs_on"] == "cpu":
        llvm = rep["llvm_options"]
        print(f"LLVM options for the CPU's code generation: {' '.join(llvm['in_effect']) or 'none'}"
              + (f" ({llvm['why_not']})" if llvm["why_not"] else ""))
    told = a.arch != "cpu" and rep["runs_on"] == "cpu" and any(d["problem"] for d in vk["devices"])
    why = " (no usable GPU backend: see above)" if told else (f" ({rep['why']})" if rep["why"] else "")
    print(f"--arch {a.arch} runs on: {rep['runs_on'] or 'nothing (error)'}{why}")
    return 0 if rep["runs_on"] else 2


def cmd_compile(a) -> int:
    """Compile the evaluation kernels into Taichi's cache ahead, several processes at once."""
    from tqdm import tqdm

    from evolution.precompile import evaluation_job, run_jobs

    jobs = [evaluation_job(m, a.arch, a.precision, t) for t in (a.threads or [None]) for m in a.medium]
    bar = tqdm(total=len(jobs), desc="compile", unit="job")

    def progress(done, total, name):
        bar.update(1)
        tqdm.write(f"compiled: {name}", file=sys.stderr)

    out = run_jobs(jobs, a.jobs or os.cpu_count() or 1, progress)
    bar.close()
    print(json.dumps(out))
    return 0
