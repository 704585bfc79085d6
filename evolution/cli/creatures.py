"""The commands for the creatures other than the dog (creatures/): evolve, eval and replay take a
creature task or a creature's run directory where they take the dog's."""

from __future__ import annotations

import json
import os

import numpy as np


def _init(a) -> None:
    """Taichi on the asked backend, its banner kept off stdout (--json output stays JSON)."""
    import tiphys
    from evolution.quiet import stdout_to_stderr

    with stdout_to_stderr():
        tiphys.init(a.arch or "cpu")


def is_creature_task(name: str) -> bool:
    from creatures.tasks import TASKS

    return name in TASKS


def is_creature_run(what: str) -> bool:
    """Whether ``what`` is a creature's run directory, its best.npz, or a shipped creature behaviour."""
    from creatures.shipped import path as shipped

    path = os.path.join(what, "best.npz") if os.path.isdir(what) else (shipped(what) or what)
    if not (path.endswith(".npz") and os.path.exists(path)):
        return False
    with np.load(path) as d:
        return "task" in d.files and is_creature_task(str(d["task"]))


def evolve(a) -> int:
    from tqdm import tqdm

    from creatures.run import RECIPES, Recipe, evolve

    _init(a)
    recipe = RECIPES.get(a.task, Recipe())
    options = {k: getattr(a, k) for k in ("population", "generations") if getattr(a, k) is not None}
    if options:
        from dataclasses import replace

        recipe = replace(recipe, **options)
    if os.path.exists(os.path.join(a.out, "config.json")) and not a.resume:  # before the bar: the error alone
        raise ValueError(f"{a.out}: already holds a run; resume it (--resume) or choose another directory")
    bar = tqdm(total=recipe.generations, desc=f"evolve {a.task}", unit="gen")

    def progress(m):
        bar.n = m["generation"]
        bar.set_postfix(best=f"{m['best']:.3g}", mean=f"{m['mean']:.3g}")

    s = evolve(a.task, a.out, seed=a.seed or 0, recipe=recipe, resume=a.resume, progress=progress)
    bar.close()
    print(f"{a.task}: chose {s['chosen']} ({s['validation_successes']}/{s['validation_starts']} validation starts), "
          f"{s['wall_s']:.0f} s; results in {a.out}")
    return 0


def evaluate(a) -> int:
    from creatures.run import measure

    _init(a)
    if a.starts is None:
        raise ValueError("eval: a creature is measured on drawn starts: give --starts N")
    r = measure(a.what, a.starts, seed=a.seed)
    if a.json:
        print(json.dumps(r))
        return 0
    lo, hi = r["success_ci"]
    print(f"{a.what}: success {100 * r['success_rate']:.0f}% ({r['successes']}/{r['starts']}; 95% CI "
          f"{100 * lo:.0f}-{100 * hi:.0f}%) on starts drawn from {r['task']}'s distribution (seed {a.seed}, "
          f"{r['stream']} stream)")
    from creatures.tasks import get_task

    task = get_task(r["task"])
    for i, o in enumerate(r["outcomes"]):
        print(f"  {i}: success={o['success']} goal={o['start']['goal']} {task.describe(o)}")
    return 0


def replay(a) -> int:
    from creatures.run import recordings
    from creatures.tasks import get_task
    from renders.video import write_video

    _init(a)
    if not a.video:
        raise ValueError("replay: a creature's replay writes a video: give --video FILE.webm")
    recs = recordings(a.what, 4 if a.grid else 1)
    task = get_task(recs[0]["task"])
    labels = [f"goal ({r['light_pos'][0][0]:.1f}, {r['light_pos'][0][1]:.1f}, {r['light_pos'][0][2]:.1f}) m"
              for r in recs]
    path = write_video(recs, a.video, camera=a.camera or task.camera, title=f"{task.name} (held-out starts)",
                       labels=labels)
    print(f"wrote {path}")
    return 0


def figures(a) -> int:
    from creatures.run import log_path, recordings
    from creatures.tasks import get_task
    from renders import figures as F

    _init(a)
    os.makedirs(a.out, exist_ok=True)
    log = log_path(a.what)
    written = F.fig_fitness(log, a.out) if log else []
    recs = recordings(a.what, 6)
    written += get_task(recs[0]["task"]).figure(recs, a.out)
    for p in written[::2]:
        print(f"wrote {p} (and .pdf)")
    return 0
