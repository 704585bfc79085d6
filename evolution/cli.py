"""dogevo: the command line of the dog-evolution laboratory.

Subcommands grow with the project; each is a function registered in ``COMMANDS``.
Bad input gives one line on stderr naming the file and the problem, and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import replace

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
    """List the tasks."""
    from evolution.tasks import TASKS

    for t in TASKS.values():
        print(f"{t.name:<18} {t.env:<5} {t.fitness}  {t.duration_s:>4.0f} s  {t.summary}")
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


def _generation_bar(total: int, desc: str):
    """A progress bar over generations and the callback that moves it (best, mean, seconds)."""
    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, unit="gen")

    def progress(m):
        bar.n = m["generation"]
        bar.set_postfix(best=f"{m['best']:.4g}", mean=f"{m['mean']:.4g}", s=f"{m['elapsed_s']:.0f}")
        bar.refresh()

    return bar, progress


def cmd_evolve(a) -> int:
    """Evolve a controller for a task; resumable; writes config, log, checkpoint, best and summary."""

    from evolution.config import load_config, resume_config
    from evolution.run import evolve, on_backend
    from evolution.tasks import get_task

    options = dict(task=a.task, population=a.population, generations=a.generations, seed=a.seed, arch=a.arch)
    cfg = resume_config(a.out, a.config, **options) if a.resume else load_config(a.config, **options)
    get_task(cfg.task)
    cfg = on_backend(cfg)  # the backend started before the progress bar, so that its errors come alone
    bar, progress = _generation_bar(cfg.generations, f"evolve {cfg.task}")

    ray = None
    if a.ray is not None:
        ray = {"address": a.ray, "workers": a.ray_workers, "threads": a.ray_threads, "gpus": a.ray_gpus}
    try:
        summary = evolve(cfg, a.out, resume=a.resume, progress=progress, ray=ray)
    except BaseException:
        bar.leave = False  # the error (or the interruption) gets its line alone
        bar.close()
        raise
    bar.close()
    print(f"{cfg.task}: best {summary['best_fitness']:.4g}, success on the evaluation conditions "
          f"{100 * summary['success_rate']:.0f}%, {summary['wall_s']:.0f} s; results in {a.out}")
    return 0


def cmd_arbiter(a) -> int:
    """Evolve the arbitration of a composition: a small network choosing the behaviour from the sensors."""

    import tiphys
    from evolution.composition.arbiter import evolve_arbiter
    from evolution.composition.compose import load_composition

    comp = load_composition(a.what)
    tiphys.init(a.arch)
    bar, progress = _generation_bar(a.generations, f"arbiter {comp.name}")

    summary = evolve_arbiter(comp, a.out, population=a.population, generations=a.generations, seed=a.seed,
                             sigma0=a.sigma0, resume=a.resume, progress=progress)
    bar.close()
    print(f"arbiter for {comp.name}: best {summary['best_fitness']:.4g}, success on the evaluation conditions "
          f"{100 * summary['success_rate']:.0f}%, {summary['wall_s']:.0f} s; results in {a.out} "
          f"(run it: arbiter = \"{os.path.join(a.out, 'best.npz')}\" in a composition file)")
    return 0


def cmd_tune(a) -> int:
    """Tune one behaviour of a composition inside it: evolve its genome while the sequence runs."""

    import tiphys
    from evolution.composition.compose import TuneRecipe, load_composition
    from evolution.composition.tune import check_tunable, tune_recipe

    comp = load_composition(a.what)
    # unset options come from the composition's [tuned] recipe for this behaviour (all its stages),
    # else the defaults; --generations, --seed and --sigma0 set the first stage's
    recipe = {r.behaviour: r for r in comp.tuned}.get(a.behaviour) or TuneRecipe(a.behaviour, "")
    if a.population is not None:
        recipe = replace(recipe, population=a.population)
    first = {k: getattr(a, k) for k in ("generations", "seed", "sigma0")}
    stages = recipe.stages()
    total = (first["generations"] or stages[0].generations) + sum(st.generations for st in stages[1:])
    check_tunable(comp, a.behaviour, recipe.population, total)
    tiphys.init(a.arch)
    bar, progress = _generation_bar(total, f"tune {a.behaviour} in {comp.name}")
    summary = tune_recipe(comp, recipe, a.out, resume=a.resume, progress=progress, start=a.start or None, **first)
    bar.close()
    print(f"{a.behaviour} tuned in {comp.name}: best {summary['best_fitness']:.4g}, success on the evaluation "
          f"conditions {100 * summary['success_rate']:.0f}%, {summary['wall_s']:.0f} s; results in {a.out} "
          f"(use it: {a.behaviour} = \"{os.path.join(a.out, 'best.npz')}\" in the composition's [behaviours])")
    return 0


def _parse_light(text: str):
    """X,Y in metres (x forward, y to the left of the start) from --light."""
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"--light {text!r}: expected X,Y in metres") from None
    if not (np.isfinite(x) and np.isfinite(y)):
        raise ValueError(f"--light {text!r}: X and Y must be finite")
    return x, y


def _load_behaviour(what: str):
    """(task, ControllerSpec, genome) from a run directory or a shipped behaviour's name."""
    from evolution.behaviours import load_behaviour

    return load_behaviour(what)


def _print_measured(r) -> None:
    from evolution.starts import fmt_rate

    engine = f", in {r['engine']}" if r.get("engine", "tiphys") != "tiphys" else ""
    print(f"{r['what']}: success {fmt_rate(r)} on starts drawn from its task's distribution "
          f"(seed {r['seed']}, {r['stream']} stream, {r['physics']} physics{engine})")
    for i, o in enumerate(r["outcomes"]):
        st = o["start"]
        seq = "  " + " > ".join(b for b, _ in o["behaviours"]) if "behaviours" in o else ""
        print(f"  {i}: success={o['success']} heading={st['yaw_deg']:.0f} deg light=({st['light'][1]:.2f}, "
              f"{st['light'][2]:.2f}) m final_distance={o['final_distance']:.2f} m fell={o['fell']}{seq}")


def _measured(a, run) -> int:
    """--starts N: measure on drawn starts and print (or --json) the rate with its interval."""
    from evolution.measure import parse_vary

    if a.starts < 1:
        raise ValueError(f"--starts must be at least 1, got {a.starts}")
    if a.light or a.repeats != 1:
        raise ValueError("--starts draws the starts itself: leave out --light and --repeats")
    r = run(n_starts=a.starts, seed=a.seed, physics=a.physics, vary=parse_vary(a.vary))
    if a.json:
        print(json.dumps(r))
    else:
        _print_measured(r)
    return 0


def cmd_eval(a) -> int:
    """Run a behaviour (run directory or shipped name) on drawn starts, its task's evaluation conditions or a light."""
    import tiphys
    from dog import light
    from evolution.evaluate import Evaluator
    from evolution.measure import measure_behaviour, physics_options
    from evolution.quiet import stdout_to_stderr
    from evolution.tasks import Condition

    with stdout_to_stderr():
        tiphys.init(a.arch)
    task, spec, genome = _load_behaviour(a.what)
    if a.starts is not None:
        return _measured(a, lambda **kw: {**measure_behaviour((task, spec, genome), engine=a.engine, **kw),
                                          "what": a.what})
    if a.engine != "tiphys":
        raise ValueError("--engine mujoco measures on drawn starts: give --starts N")
    conds = task.evaluate
    if a.light:
        x, y = _parse_light(a.light)
        conds = (Condition(task.evaluate[0].posture, 0.0, tuple(light.fixed(x, y))),)
    out = Evaluator(task, 1, spec, conditions=_repeated(conds, a.repeats),
                    worlds_options=physics_options(a.physics)).outcomes(genome[None])
    agg = _outcome_summary(task.name, out, task.duration_s, len(conds))
    if a.json:
        print(json.dumps(agg))
    else:
        _print_rate(task.name, agg, len(out))
        for i, o in enumerate(out):
            print(f"  {i}: success={o['success']} fell={o['fell']} final_distance={o['final_distance']:.2f} m "
                  f"distance={o['distance']:.2f} m heading_change={o['heading_change_deg']:.0f} deg "
                  f"stood={o['stood']} afloat={o['afloat']:.2f}")
    return 0


def cmd_replay(a) -> int:
    """Replay a behaviour on its first evaluation condition (or a light you place): video and/or recording."""
    import tiphys
    from dog import light
    from evolution.quiet import stdout_to_stderr
    from evolution.replay import record, record_worlds
    from evolution.tasks import Condition
    from renders.recording import save_recording
    from renders.video import write_video

    if not a.video and not a.record:
        raise ValueError("replay: give --video FILE.mp4 and/or --record FILE.npz")
    with stdout_to_stderr():
        tiphys.init(a.arch)
    task, spec, genome = _load_behaviour(a.what)
    cond = task.evaluate[0]
    if a.light:
        x, y = _parse_light(a.light)
        cond = Condition(cond.posture, 0.0, tuple(light.fixed(x, y)))
    if a.grid:
        if not a.video or a.record or a.light:
            raise ValueError("replay --grid: give --video FILE.mp4 only (no --record, no --light)")
        recs = record_worlds(task, spec, genome[None], task.evaluate)
        labels = [f"heading {c.yaw_deg:g} deg" + ("" if task.fitness == "F1" else
                                                    f", light at ({c.light[1]:g}, {c.light[2]:g}) m")
                  for c in task.evaluate]
        path = write_video(recs, a.video, camera=a.camera, title=f"{task.name}: evaluation conditions",
                           labels=labels)
        print(f"wrote {path}")
        return 0
    rec = record(task, spec, genome, cond)
    if a.record:
        save_recording(rec, a.record)
        print(f"wrote {a.record}")
    if a.video:
        path = write_video(rec, a.video, camera=a.camera, title=f"{task.name} ({os.path.basename(a.what)})")
        print(f"wrote {path}")
    return 0


def _repeated(conds, repeats: int) -> tuple:
    """The conditions, then ``repeats - 1`` more copies of them whose start jitter is drawn again
    (seed + 7919 k): how much a success depends on the exact start (jitter 0: the same run again)."""
    if repeats < 1:
        raise ValueError(f"--repeats must be at least 1, got {repeats}")
    return tuple(replace(c, seed=c.seed + 7919 * k) for k in range(repeats) for c in conds)


def _print_rate(what, agg, n_episodes):
    print(f"{what}: success {100 * agg['success_rate']:.0f}% of {n_episodes} episode(s)")
    if "repeats" in agg:
        print("  success by condition over", agg["repeats"], "starts each:",
              ", ".join(f"{100 * v:.0f}%" for v in agg["success_by_condition"]))


def _outcome_summary(name, out, duration_s, n_conditions=None) -> dict:
    """Means over the episodes; with repeated conditions (``n_conditions`` < len(out)) also each
    condition's success rate over its repeats."""
    keys = ("final_distance", "min_distance", "distance", "forward", "heading_change_deg", "afloat",
            "time_to_stand_s", "stood_fraction")
    agg = {"task": name, "success": all(o["success"] for o in out),
           "success_rate": float(np.mean([o["success"] for o in out])), "fell": any(o["fell"] for o in out),
           "duration_s": duration_s, "stood": all(o["stood"] for o in out)}
    for k in keys:
        vals = [o[k] for o in out if o[k] is not None]
        agg[k] = float(np.mean(vals)) if vals else None
    n = n_conditions or len(out)
    if n < len(out):
        ok = np.array([o["success"] for o in out], float).reshape(-1, n)
        agg["repeats"] = len(ok)
        agg["success_by_condition"] = [float(v) for v in ok.mean(axis=0)]
    agg["conditions"] = out
    return agg


def cmd_compose(a) -> int:
    """Run a composition of behaviours (land, water or FILE.toml) on its evaluation conditions or a light."""
    import tiphys
    from dog import light
    from evolution.composition.compose import Composer, load_composition
    from evolution.quiet import stdout_to_stderr
    from evolution.tasks import Condition

    comp = load_composition(a.what)
    with stdout_to_stderr():
        tiphys.init(a.arch)
    if a.starts is not None:
        if a.video or a.figures:
            raise ValueError("compose --starts: measures only (leave out --video and --figures)")
        from evolution.measure import measure_composition

        return _measured(a, lambda **kw: measure_composition(comp, **kw))
    conds = comp.conditions
    if a.light:
        x, y = _parse_light(a.light)
        conds = (Condition(comp.posture, 0.0, tuple(light.fixed(x, y))),)
    from evolution.measure import physics_options

    composer = Composer(comp, _repeated(conds, a.repeats), worlds_options=physics_options(a.physics))
    if a.video or a.figures:
        from evolution.replay import collect_worlds

        frames, keep = collect_worlds(composer.ev)
        out = composer.run(on_step=keep)
        recs = frames()
        if a.video:
            from renders.video import write_video

            labels = [" > ".join(b for b, _ in o["behaviours"]) for o in out]
            path = write_video(recs if len(recs) > 1 else recs[0], a.video, title=f"composition {comp.name}",
                               labels=labels)
            print(f"wrote {path}", file=sys.stderr)
        if a.figures:
            from renders import figures as F

            os.makedirs(a.figures, exist_ok=True)
            paths = F.fig_trajectories(recs, a.figures, name=f"{comp.name}-composition-trajectories")
            paths += F.fig_tilts(recs, a.figures, name=f"{comp.name}-composition-tilt")
            print("wrote " + ", ".join(paths), file=sys.stderr)
    else:
        out = composer.run()
    agg = _outcome_summary(comp.name, out, comp.duration_s, len(conds))
    if a.json:
        print(json.dumps(agg))
    else:
        _print_rate(f"composition {comp.name}", agg, len(out))
        for i, o in enumerate(out):
            seq = " > ".join(f"{b} ({t:g} s)" for b, t in o["behaviours"])
            print(f"  {i}: success={o['success']} final_distance={o['final_distance']:.2f} m fell={o['fell']} "
                  f"afloat={o['afloat']:.2f}  {seq}")
    return 0


def cmd_show(a) -> int:
    """Replay a shipped behaviour (or a run) on its evaluation conditions: video, figures, outcomes in DIR."""
    import tiphys
    from evolution.behaviours import shipped_names
    from evolution.quiet import stdout_to_stderr
    from evolution.replay import record_worlds
    from renders import figures as F
    from renders.video import write_video

    what = a.what
    if what is None:
        names = shipped_names()
        what = next((n for n in ("walk-to-light", "walk", "stand-up", "swim") if n in names), None)
        if what is None:
            raise ValueError("show: no behaviour shipped with this installation; give a run directory")
    with stdout_to_stderr():
        tiphys.init(a.arch)
    task, spec, genome = _load_behaviour(what)
    os.makedirs(a.out, exist_ok=True)
    t0 = time.perf_counter()
    print(f"{what}: {task.summary}; simulating its {len(task.evaluate)} evaluation conditions ...", file=sys.stderr)
    with stdout_to_stderr():
        recs = record_worlds(task, spec, genome[None], task.evaluate)
    from evolution.evaluate import Evaluator

    out = Evaluator(task, 1, spec, conditions="evaluate").outcomes(genome[None])
    agg = _outcome_summary(task.name, out, task.duration_s)
    with open(os.path.join(a.out, "outcome.json"), "w", encoding="utf-8") as f:
        json.dump(agg, f, indent=1)
    labels = [f"condition {i + 1}: {'success' if o['success'] else 'failure'}" for i, o in enumerate(out)]
    print("rendering the video ...", file=sys.stderr)
    video = write_video(recs, os.path.join(a.out, f"{task.name}.mp4"), title=f"{task.name}: evaluation conditions",
                        labels=labels)
    written = F.fig_trajectories(recs, a.out) + F.fig_cpg(F.light_on_the_right(recs), a.out)
    written += F.fig_gait(recs[0], a.out) + (F.fig_tilt(recs[0], a.out) if task.name == "stand-up" else [])
    from evolution.behaviours import behaviour_log

    log = behaviour_log(what)
    if log:
        written += F.fig_fitness(log, a.out)
    print(f"{task.name}: success on {sum(o['success'] for o in out)} of {len(out)} evaluation conditions "
          f"({time.perf_counter() - t0:.0f} s)")
    print(f"  video:    {video}")
    print(f"  figures:  {', '.join(p for p in written if p.endswith('.png'))} (and .pdf)")
    print(f"  outcomes: {os.path.join(a.out, 'outcome.json')}")
    return 0


def cmd_reproduce(a) -> int:
    """Every experiment of the report end to end: evolve, compose, evaluate, render, DIR/report.md."""
    from tqdm import tqdm

    import tiphys
    from evolution.quiet import stdout_to_stderr
    from evolution.reproduce import reproduce, status

    if a.status:
        st = status(a.out, quick=a.quick, seed=a.seed, part=a.part)
        if a.json:
            print(json.dumps(st, indent=1))
            return 0
        for r in st["stages"]:
            ok = "" if r.get("success_rate") is None else f"  success {100 * r['success_rate']:.0f}%"
            print(f"{r['stage']:<34} {r['done']:>3} / {r['generations']:<3} generations{ok}")
        print(f"{100 * st['fraction']:.0f}% of the planned work ({st['work_done']:,.0f} of {st['work_total']:,.0f} "
              f"simulated dog-seconds); report.md {'written' if st['report'] else 'not yet written'}")
        return 0

    with stdout_to_stderr():
        tiphys.init(a.arch, threads=a.threads)
    t0 = time.perf_counter()
    bar = []  # one bar over every generation of the run, made at the first call

    def log(msg):
        tqdm.write(f"[{time.perf_counter() - t0:7.0f} s] {msg}", file=sys.stderr)

    def progress(done, total, label):
        if not bar:
            # the work is simulated dog-seconds (population x conditions x episode), so the time
            # left is estimated from how fast this machine simulates, not from generations of any size
            bar.append(tqdm(total=total, initial=done, desc="reproduce", unit="dog-s", unit_scale=True,
                            file=sys.stderr))
        bar[0].set_postfix_str(label, refresh=False)
        bar[0].update(done - bar[0].n)

    with stdout_to_stderr():
        res = reproduce(a.out, quick=a.quick, seed=a.seed, arch=a.arch, log=log, progress=progress, part=a.part)
    if bar:
        bar[0].close()
    if a.part:
        print(f"{a.part}: evolved and tuned in {a.out} ({res['wall_s'] / 60:.1f} min); "
              "run without --part for the report")
        return 0
    print(f"wrote {os.path.join(a.out, 'report.md')} ({len(res['experiments'])} behaviours, "
          f"{len(res['compositions'])} compositions, {res['wall_s'] / 60:.1f} min); videos in "
          f"{os.path.join(a.out, 'videos')}, figures in {os.path.join(a.out, 'figures')}")
    return 0


def cmd_ablate(a) -> int:
    """Re-evaluate a behaviour (or, with --evolve, evolve afresh) under a grid of physics variants."""
    from tqdm import tqdm

    import tiphys
    from dog.controller import ControllerSpec
    from evolution import ablate as A
    from evolution.config import EvolveConfig
    from evolution.quiet import stdout_to_stderr
    from evolution.run import make_optimizer_for
    from evolution.tasks import TASKS, get_task

    grid = A.parse_grid(a.grid)
    if a.seeds < 1:
        raise ValueError("--seeds must be at least 1")
    if a.starts < 0 or (a.starts and a.evolve):
        raise ValueError("--starts N (N >= 1) re-evaluates a behaviour on N drawn starts per seed; not with --evolve")
    if a.evolve and a.what in TASKS:
        task, spec, genome = get_task(a.what), ControllerSpec(), None
    else:
        task, spec, genome = _load_behaviour(a.what)
    A.check_grid(task, grid)
    with stdout_to_stderr():
        tiphys.init(a.arch)
    n_cells = len(A.cells(grid))
    if a.evolve:
        cfg = EvolveConfig(task=task.name, population=a.population, generations=a.generations,
                           hidden=spec.hidden)
        groups = len({A._batch_key(c) for c in A.cells(grid)})
        bar = tqdm(total=a.generations * groups, desc=f"ablate {task.name} (evolve)", unit="gen", file=sys.stderr)

        def make_opt(k):
            from dataclasses import replace

            return make_optimizer_for(replace(cfg, seed=k), spec.genome_length)

        with stdout_to_stderr():
            rows = A.ablate_evolve(task, spec, grid, a.seeds, a.population, a.generations, make_opt,
                                   progress=bar.update)
    else:
        bar = tqdm(total=n_cells * a.seeds, desc=f"ablate {task.name}", unit="cell", file=sys.stderr)
        with stdout_to_stderr():
            rows = A.ablate_behaviour(task, spec, genome, grid, a.seeds, progress=bar.update, starts=a.starts)
    bar.close()
    res = A.write_outputs(a.out, task, grid, rows, "evolved afresh" if a.evolve else "re-evaluated", a.what)
    m = res["metric"]
    for s in res["summary"]:
        lo, hi = s["success_ci"]
        print(f"{s['cell']:<40} success {s['success']:.2f} (95% CI {lo:.2f}-{hi:.2f}, n {s['n']})   {m} {s[m]:.3g} "
              f"± {s[m + '_ci95']:.2g}")
    print(f"wrote {os.path.join(a.out, 'ablation.csv')}, ablation.md and ablation.png")
    return 0


def cmd_figures(a) -> int:
    """Write the figures that apply to a behaviour (PNG and PDF): fitness, trajectories, tilt, CPG, gait."""
    import tiphys
    from evolution.quiet import stdout_to_stderr
    from evolution.replay import record
    from renders import figures as F

    with stdout_to_stderr():
        tiphys.init(a.arch)
    task, spec, genome = _load_behaviour(a.what)
    os.makedirs(a.out, exist_ok=True)
    written = []
    from evolution.behaviours import behaviour_log

    log = behaviour_log(a.what)
    if log:
        written += F.fig_fitness(log, a.out)
    recs = [record(task, spec, genome, c) for c in task.evaluate]
    written += F.fig_trajectories(recs, a.out)
    written += F.fig_cpg(F.light_on_the_right(recs), a.out)
    written += F.fig_gait(recs[0], a.out)
    if task.name == "stand-up":
        written += F.fig_tilt(recs[0], a.out)
    for p in written[::2]:
        print(f"wrote {p} (and .pdf)")
    return 0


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


COMMANDS = {"backends": cmd_backends, "demo": cmd_demo, "eval": cmd_eval, "replay": cmd_replay,
            "figures": cmd_figures, "compose": cmd_compose,
            "reproduce": cmd_reproduce, "ablate": cmd_ablate, "show": cmd_show,
            "export-mjcf": cmd_export_mjcf, "cpg": cmd_cpg, "tasks": cmd_tasks, "evolve": cmd_evolve,
            "arbiter": cmd_arbiter, "tune": cmd_tune, "compile": cmd_compile}


def _measure_options(p) -> None:
    p.add_argument("--starts", type=int, metavar="N",
                   help="N starts drawn from the task's distribution, in one batch: the success rate with its "
                        "Wilson 95%% interval and every start's outcome")
    p.add_argument("--seed", type=int, default=0, help="with --starts: which draw (the held-out stream)")
    p.add_argument("--physics", default="nominal", choices=["nominal", "refined", "coarse"],
                   help="refined: half the timestep and twice the solver iterations; coarse: twice the timestep")
    p.add_argument("--vary", action="append", metavar="NAME=X",
                   help="with --starts: widen (X > 1), narrow or switch off (0) a physical variation: friction, "
                        "mass, motor, density, push, noise, or all (repeatable, or comma-separated)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="dogevo", description="Neuro-evolution of simulated dogs on the tiphys engine.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    d = sub.add_parser("demo", help=cmd_demo.__doc__)
    d.add_argument("--model", help="an MJCF file (default: the report's dog)")
    d.add_argument("--worlds", type=int, default=4, help="worlds simulated at once (ground friction varies)")
    d.add_argument("--seconds", type=float, default=3.0)
    d.add_argument("--drop", type=float, default=0.05, help="start this far above the model's own pose (m)")
    d.add_argument("--amplitude", type=float, default=0.04, help="servo rhythm amplitude (rad)")
    d.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    d.add_argument("--out", help="write the summary as JSON here")
    e = sub.add_parser("export-mjcf", help=cmd_export_mjcf.__doc__)
    e.add_argument("dir", help="output folder (created if missing)")
    e.add_argument("--no-ground", action="store_true", help="leave out the ground plane")
    c = sub.add_parser("cpg", help=cmd_cpg.__doc__)
    c.add_argument("--gait", default="trot", choices=["trot", "pace", "bound", "walk", "gallop"])
    c.add_argument("--duration", type=float, default=10.0, help="seconds")
    c.add_argument("--out", required=True, help="FILE.npz")
    c.add_argument("--dt", type=float, default=0.01, help="control period (s)")
    c.add_argument("--mu", type=float, default=1.0, help="squared amplitude")
    c.add_argument("--omega-stance", type=float, default=2 * np.pi, help="rad/s")
    c.add_argument("--omega-swing", type=float, default=4 * np.pi, help="rad/s")
    c.add_argument("--coupling", type=float, default=None, help="coupling strength (default 1)")
    sub.add_parser("tasks", help=cmd_tasks.__doc__)
    bk = sub.add_parser("backends", help=cmd_backends.__doc__)
    bk.add_argument("--arch", default="gpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    bk.add_argument("--json", action="store_true", help="print one JSON object")
    v = sub.add_parser("evolve", help=cmd_evolve.__doc__)
    v.add_argument("task")
    v.add_argument("--population", type=int)
    v.add_argument("--generations", type=int)
    v.add_argument("--seed", type=int)
    v.add_argument("--arch", choices=["cpu", "gpu", "cuda", "vulkan"])
    v.add_argument("--out", required=True)
    v.add_argument("--config", help="a TOML file of evolution.config.EvolveConfig fields")
    v.add_argument("--resume", action="store_true", help="continue from DIR/checkpoint.npz")
    v.add_argument("--ray", nargs="?", const="", metavar="ADDRESS",
                   help="evaluate on Ray workers: no ADDRESS starts a local cluster, 'auto' joins the running one")
    v.add_argument("--ray-workers", type=int, help="number of Ray actors (default: cluster CPUs / --ray-threads)")
    v.add_argument("--ray-threads", type=int, default=1, help="CPU threads per Ray actor (default 1)")
    v.add_argument("--ray-gpus", type=float, default=0.0, help="GPUs per Ray actor, with --arch gpu (default 0)")
    co = sub.add_parser("compile", help=cmd_compile.__doc__)
    co.add_argument("--medium", nargs="+", default=["land", "water"], choices=["land", "water"])
    co.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    co.add_argument("--precision", default="f32", choices=["f32", "f64"])
    co.add_argument("--threads", type=int, action="append",
                    help="CPU thread count to compile for (repeatable; default: all cores, as evolve; "
                         "1 for Ray workers with --ray-threads 1)")
    co.add_argument("--jobs", type=int, help="processes at once (default: the CPU count)")
    ev = sub.add_parser("eval", help=cmd_eval.__doc__)
    ev.add_argument("what", help="a run directory (with best.npz) or a shipped behaviour's name")
    ev.add_argument("--light", help="X,Y: one light at this place (m, x forward, y left of the start)")
    ev.add_argument("--json", action="store_true", help="print one JSON object")
    ev.add_argument("--repeats", type=int, default=1,
                    help="run each condition N times, the start jitter drawn again each time (robustness)")
    ev.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    ev.add_argument("--engine", default="tiphys", choices=["tiphys", "mujoco"],
                    help="mujoco: the same controller (a numpy reference) drives the exported dog in MuJoCo "
                         "(land tasks, with --starts)")
    _measure_options(ev)
    rp = sub.add_parser("replay", help=cmd_replay.__doc__)
    rp.add_argument("what", help="a run directory (with best.npz) or a shipped behaviour's name")
    rp.add_argument("--video", help="FILE.mp4")
    rp.add_argument("--record", help="FILE.npz: the documented recording (renders/recording.py)")
    rp.add_argument("--camera", default="follow", choices=["follow", "fixed", "top"])
    rp.add_argument("--light", help="X,Y: one light at this place (m, x forward, y left of the start)")
    rp.add_argument("--grid", action="store_true", help="every evaluation condition, one tile each, in one video")
    rp.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    cp = sub.add_parser("compose", help=cmd_compose.__doc__)
    cp.add_argument("what", help="land, water (shipped) or FILE.toml")
    cp.add_argument("--light", help="X,Y: one light at this place (m, x forward, y left of the start)")
    cp.add_argument("--json", action="store_true", help="print one JSON object")
    cp.add_argument("--repeats", type=int, default=1,
                    help="run each condition N times, the start jitter drawn again each time (robustness)")
    cp.add_argument("--video", help="FILE.mp4: every condition, one tile each")
    cp.add_argument("--figures", help="DIR: top view of every condition's path and its tilt (eq. 9) over time")
    cp.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    _measure_options(cp)
    ar = sub.add_parser("arbiter", help=cmd_arbiter.__doc__)
    ar.add_argument("what", help="land, water (shipped) or FILE.toml, with [[train]] conditions")
    ar.add_argument("--population", type=int, default=16)
    ar.add_argument("--generations", type=int, default=10)
    ar.add_argument("--seed", type=int, default=0)
    ar.add_argument("--sigma0", type=float, default=0.5, help="initial spread of the weights around zero")
    ar.add_argument("--out", required=True)
    ar.add_argument("--resume", action="store_true", help="continue from DIR/checkpoint.npz")
    ar.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    tu = sub.add_parser("tune", help=cmd_tune.__doc__)
    tu.add_argument("what", help="land, water (shipped) or FILE.toml, with [[train]] conditions")
    tu.add_argument("behaviour", help="the name of one of its behaviours (its [behaviours] key)")
    tu.add_argument("--population", type=int, help="default: the composition's [tuned] recipe, else 32")
    tu.add_argument("--generations", type=int, help="default: the recipe's, else 20")
    tu.add_argument("--seed", type=int, help="default: the recipe's, else 0")
    tu.add_argument("--sigma0", type=float, help="initial spread around the start genome (recipe's, else 0.1)")
    tu.add_argument("--start", help="the behaviour to start from (default: the recipe's 'from', else the "
                                    "composition's own)")
    tu.add_argument("--out", required=True)
    tu.add_argument("--resume", action="store_true", help="continue from DIR/checkpoint.npz")
    tu.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    sh = sub.add_parser("show", help=cmd_show.__doc__)
    sh.add_argument("what", nargs="?", help="a shipped behaviour or a run directory (default: a shipped one)")
    sh.add_argument("--out", default="dogevo-show")
    sh.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    rr = sub.add_parser("reproduce", help=cmd_reproduce.__doc__)
    rr.add_argument("--out", required=True)
    rr.add_argument("--quick", action="store_true", help="toy sizes, in minutes (not results)")
    rr.add_argument("--seed", type=int, default=0)
    rr.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    rr.add_argument("--part", choices=["land", "water"],
                    help="evolve and tune only this half (to share the work between two processes or machines "
                         "on the same --out); then run without --part for the videos, compositions and report")
    rr.add_argument("--threads", type=int, help="CPU threads (default: all cores; 1 each for two --part runs)")
    rr.add_argument("--status", action="store_true", help="print where the run in --out stands and exit")
    rr.add_argument("--json", action="store_true", help="with --status: as JSON")
    ab = sub.add_parser("ablate", help=cmd_ablate.__doc__)
    ab.add_argument("what", help="a behaviour (run directory or shipped name); with --evolve also a task name")
    ab.add_argument("--grid", action="append", default=[], help="NAME=V1,V2,... (repeatable); see docs/ablations.md")
    ab.add_argument("--seeds", type=int, default=1, help="K seeds per cell")
    ab.add_argument("--starts", type=int, default=0,
                    help="N starts drawn from the task's distribution per seed (default: its evaluation conditions)")
    ab.add_argument("--evolve", action="store_true", help="evolve afresh under each variant")
    ab.add_argument("--population", type=int, default=32)
    ab.add_argument("--generations", type=int, default=10)
    ab.add_argument("--out", required=True)
    ab.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    fg = sub.add_parser("figures", help=cmd_figures.__doc__)
    fg.add_argument("what", help="a run directory (with best.npz) or a shipped behaviour's name")
    fg.add_argument("--out", required=True)
    fg.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    return p


RESUMABLE = ("evolve", "arbiter", "tune", "reproduce")  # the commands that take --resume (reproduce: rerun)


def main(argv=None) -> int:
    p = build_parser()
    a = p.parse_args(argv)
    if a.command is None:
        p.print_help()
        return 0
    from evolution.quiet import stdout_to_stderr

    with stdout_to_stderr():  # Taichi's banner must not pollute --json output
        from tiphys import MJCFError, ModelError

    try:
        return COMMANDS[a.command](a)
    except KeyboardInterrupt:
        out = getattr(a, "out", None)
        again = "the same command" if a.command == "reproduce" else "the same command with --resume"
        how = f"; every file in {out} is whole: run {again} to continue" if out and a.command in RESUMABLE else ""
        print(f"dogevo {a.command}: interrupted{how}", file=sys.stderr)
        return 130
    except (MJCFError, ModelError, ValueError, OSError, ImportError, RuntimeError) as e:
        print(f"dogevo {a.command}: error: {e}", file=sys.stderr)
        return 2
    except Exception as e:  # noqa: BLE001 - an internal error: one line, the traceback in a file
        import tempfile
        import traceback

        fd, path = tempfile.mkstemp(prefix=f"dogevo-{a.command}-", suffix=".txt")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            traceback.print_exc(file=f)
        print(f"dogevo {a.command}: internal error ({type(e).__name__}: {e}); the traceback is in {path}",
              file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
