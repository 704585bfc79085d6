"""Commands that evolve: evolve, arbiter, tune, reproduce, ablate."""


from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import replace

from .common import (
    generation_bar,
    load_behaviour_arg,
)


def cmd_evolve(a) -> int:
    """Evolve a controller for a task; resumable; writes config, log, checkpoint, best and summary."""

    from evolution.config import load_config, resume_config
    from evolution.run import evolve, on_backend
    from evolution.tasks import get_task

    from . import creatures

    if creatures.is_creature_task(a.task):
        return creatures.evolve(a)

    options = dict(task=a.task, population=a.population, generations=a.generations, seed=a.seed, arch=a.arch)
    cfg = resume_config(a.out, a.config, **options) if a.resume else load_config(a.config, **options)
    get_task(cfg.task)
    cfg = on_backend(cfg)  # the backend started before the progress bar, so that its errors come alone
    bar, progress = generation_bar(cfg.generations, f"evolve {cfg.task}")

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
    if summary.get("stopped_early"):
        v = summary["validation"]
        print(f"{cfg.task}: stopped after {summary['generations']} of {cfg.generations} generations: "
              f"{v['chosen']} succeeds on {100 * v['success_rate']:.0f}% of {v['starts']} validation starts "
              f"and {100 * v['confirmed']:.0f}% of {v['starts']} others (stop_success {cfg.stop_success:g})")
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
    bar, progress = generation_bar(a.generations, f"arbiter {comp.name}")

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
    from evolution.composition.compose import CompositionError, TuneRecipe, load_composition
    from evolution.composition.tune import check_tunable, tune_recipe

    comp = load_composition(a.what)
    # unset options come from the composition's [tuned] recipe for this behaviour (all its stages),
    # else the defaults; --generations, --seed and --sigma0 set the first stage's
    recipe = {r.behaviour: r for r in comp.tuned}.get(a.behaviour) or TuneRecipe(a.behaviour, "")
    for k in ("optimizer", "population", "train_starts", "validation_starts"):
        if getattr(a, k) is not None:
            recipe = replace(recipe, **{k: getattr(a, k)})
    if a.stages is not None:
        try:
            recipe = recipe.first_stages(a.stages)
        except CompositionError as e:
            raise CompositionError(f"composition {comp.name}: {e}") from None
    first = {k: getattr(a, k) for k in ("generations", "seed", "sigma0")}
    stages = recipe.stages()
    total = (first["generations"] or stages[0].generations) + sum(st.generations for st in stages[1:])
    check_tunable(comp, a.behaviour, recipe.population, total, drawn=recipe.train_starts > 0)
    tiphys.init(a.arch)
    bar, progress = generation_bar(total, f"tune {a.behaviour} in {comp.name}")
    summary = tune_recipe(comp, recipe, a.out, resume=a.resume, progress=progress, start=a.start or None, **first)
    bar.close()
    print(f"{a.behaviour} tuned in {comp.name}: best {summary['best_fitness']:.4g}, success on the evaluation "
          f"conditions {100 * summary['success_rate']:.0f}%, {summary['wall_s']:.0f} s; results in {a.out} "
          f"(use it: {a.behaviour} = \"{os.path.join(a.out, 'best.npz')}\" in the composition's [behaviours])")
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

    try:
        with stdout_to_stderr():
            res = reproduce(a.out, quick=a.quick, seed=a.seed, arch=a.arch, log=log, progress=progress,
                            part=a.part)
    finally:  # an error's line comes after the bar, not inside it
        if bar:
            bar[0].close()
    if a.part:
        print(f"{a.part}: evolved, tuned, measured and rendered in {a.out} ({res['wall_s'] / 60:.1f} min); "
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
        task, spec, genome = load_behaviour_arg(a.what)
    A.check_grid(task, grid)
    with stdout_to_stderr():
        tiphys.init(a.arch)
    n_cells = len(A.cells(grid))
    if a.evolve:
        cfg = EvolveConfig(task=task.name, population=a.population, generations=a.generations,
                           hidden=spec.hidden, interface=spec.interface)
        groups = len({A.batch_key(c) for c in A.cells(grid)})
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
