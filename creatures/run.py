"""Evolution and measurement for any registered creature task, with the dog's protocol: separable
CMA-ES trained on starts drawn afresh every generation, its best chosen on validation starts among
the last generations' best samples and means, measured on held-out test starts.

    summary = evolve("airship-to-goal", "runs/airship", seed=0)
    rate = measure("runs/airship", n_starts=64)        # {"success_rate", "success_ci", ...}

A run directory holds config.json (what ran, never rewritten), log.jsonl (a line per generation),
checkpoint.npz (the optimiser and the candidates after the last finished generation: a killed
run resumes bit for bit), best.npz and summary.json.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, dataclass

import numpy as np

from evolution.files import atomic_savez, atomic_write_text
from evolution.optim import make_optimizer
from evolution.starts import rate

from .tasks import get_task


@dataclass(frozen=True)
class Recipe:
    """What ``evolve`` runs for a creature task, fixed before it runs."""

    population: int = 32
    generations: int = 100
    train_starts: int = 8
    validation_starts: int = 32
    candidates: int = 8  # the last generations whose best sample and mean are validated
    sigma0: float = 0.3
    bound: float = 4.0  # genes in [-bound, bound]


RECIPES = {"airship-to-goal": Recipe(), "agv-to-goal": Recipe(generations=150),
           "helicopter-to-light": Recipe(generations=150), "amoebas-to-goal": Recipe(generations=150)}


def _load_json(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def evolve(task_name: str, out: str, seed: int = 0, recipe: Recipe | None = None, resume: bool = False,
           progress=None) -> dict:
    """Evolve ``task_name``'s controller into ``out`` (resumes from its checkpoint if ``resume``);
    ``progress(metrics)`` after every generation. Returns the summary."""
    task = get_task(task_name)
    recipe = recipe or RECIPES.get(task_name, Recipe())
    os.makedirs(out, exist_ok=True)
    cfg_path, ck_path = os.path.join(out, "config.json"), os.path.join(out, "checkpoint.npz")
    config = {"task": task_name, "creature": task.creature, "seed": seed, **asdict(recipe)}
    if resume and os.path.exists(cfg_path):
        if _load_json(cfg_path) != config:
            raise ValueError(f"{cfg_path}: the run was started with another configuration; resume it with that one")
    elif os.path.exists(cfg_path):
        raise ValueError(f"{out}: already holds a run; resume it (--resume) or choose another directory")
    else:
        atomic_write_text(cfg_path, json.dumps(config, indent=1) + "\n")
    episodes = task.episodes()
    dim = task.policy().genome_length
    opt = make_optimizer("cma", dim, seed=seed, bounds=(-recipe.bound, recipe.bound), pop_size=recipe.population,
                         x0=task.initial_genome(), sigma0=recipe.sigma0, diagonal=True)
    start, cands, wall, best = 0, [], 0.0, np.inf
    if resume and os.path.exists(ck_path):
        ck = np.load(ck_path)
        opt.load(os.path.join(out, "optimizer.npz"))
        start, wall, best = int(ck["generation"]), float(ck["wall_s"]), float(ck["best"])
        cands = [(str(lab), g) for lab, g in zip(ck["labels"], ck["genomes"])]
    log_path = os.path.join(out, "log.jsonl")
    for gen in range(start, recipe.generations):
        t0 = time.perf_counter()
        X = opt.ask()
        f = episodes.fitness(X, task.draw(recipe.train_starts, seed, "train", generation=gen))
        opt.tell(X, f)
        i = int(np.nanargmin(np.where(np.isfinite(f), f, np.inf)))
        cands = (cands + [(f"generation {gen + 1}", X[i]), (f"centre after {gen + 1}", opt.center())])
        cands = cands[-2 * recipe.candidates:]
        wall += time.perf_counter() - t0
        best = min(best, float(f[i]))  # on its own draw: the best seen, not a measure of the genome
        m = {"generation": gen + 1, "best": best, "generation_best": float(f[i]), "mean": float(np.nanmean(f)),
             "wall_s": round(wall, 2)}
        with open(log_path, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(m) + "\n")
        opt.save(os.path.join(out, "optimizer.npz"))
        atomic_savez(ck_path, generation=gen + 1, wall_s=wall, best=best, labels=np.array([c[0] for c in cands]),
                     genomes=np.array([c[1] for c in cands]))
        if progress:
            progress(m)
    t0 = time.perf_counter()
    val = task.draw(recipe.validation_starts, seed, "validation")
    scores = []
    for label, g in cands:
        rows = episodes.outcomes(g, val)
        scores.append((sum(r["success"] for r in rows), -float(np.mean([r["mean_distance"] for r in rows])), label))
    k = max(range(len(cands)), key=lambda j: scores[j][:2])
    wall += time.perf_counter() - t0
    atomic_savez(os.path.join(out, "best.npz"), genome=cands[k][1], task=task_name, **task.file_fields())
    summary = {"task": task_name, "creature": task.creature, "chosen": cands[k][0],
               "validation_successes": scores[k][0], "validation_starts": len(val), "wall_s": round(wall, 1),
               "generations": recipe.generations, "population": recipe.population}
    atomic_write_text(os.path.join(out, "summary.json"), json.dumps(summary, indent=1) + "\n")
    return summary


def load(what: str):
    """(task, genome) of a run directory, its best.npz, or a shipped behaviour's name (a creature's or
    the dog's)."""
    from evolution.behaviours import behaviour_path, shipped_names

    from .shipped import path as shipped

    dog = behaviour_path(what) if what in shipped_names() else None
    path = os.path.join(what, "best.npz") if os.path.isdir(what) else (shipped(what) or dog or what)
    if not os.path.exists(path):
        raise ValueError(f"{path}: no such run (expected a run directory with best.npz)")
    with np.load(path) as d:
        task = get_task(str(d["task"]))
    return task.from_file(path)


def log_path(what: str) -> str | None:
    """The generation log of a run directory or shipped behaviour, or None."""
    from .shipped import SHIPPED
    from .shipped import path as shipped

    if os.path.isdir(what):
        p = os.path.join(what, "log.jsonl")
    elif shipped(what):
        p = os.path.join(SHIPPED, f"{what}.log.jsonl")
    else:
        p = os.path.join(os.path.dirname(what), "log.jsonl")
    return p if os.path.exists(p) else None


def measure(what: str, n_starts: int = 64, seed: int = 0, stream: str = "test") -> dict:
    """The run's best on ``n_starts`` drawn starts: the rate with its Wilson interval and every
    start's outcome."""
    task, genome = load(what)
    starts = task.draw(n_starts, seed, stream)
    ep = task.episodes()
    rows = ep.outcomes(genome, starts)
    return {"what": what, "task": task.name, "seed": seed, "stream": stream,
            **rate([r["success"] for r in rows]), "outcomes": rows}


def recordings(what: str, n_starts: int = 4, seed: int = 0, stream: str = "test") -> list:
    """One recording (renders.recording's keys: t, body_pos, body_quat, model; the goal as
    light_pos) per start of the run's best on ``n_starts`` drawn starts, with its outcome."""
    task, genome = load(what)
    starts = task.draw(n_starts, seed, stream)
    ep = task.episodes()
    m = ep.run(genome[None], starts, trace=True)
    recs = []
    scalars = [k for k, v in m.items() if k not in ("diverged", "t") and np.ndim(v) == 1]
    for i in range(n_starts):
        r = {k: float(m[k][i]) for k in scalars}
        recs.append({"t": m["t"], "body_pos": m["body_pos"][:, i], "body_quat": m["body_quat"][:, i],
                     "light_pos": m["light_pos"][:, i] if "light_pos" in m else  # a moving light's path, else the goal
                     np.broadcast_to(starts.goal3(i), (len(m["t"]), 3)).copy(), "model": ep.model,
                     "water_level": m.get("water_level"), "task": task.name, "start": starts.row(i),
                     "target_name": task.target, "measured_bodies": ep.measured_bodies(),
                     "target_3d": task.env == "air",
                     "success": task.success({**r, "diverged": bool(m["diverged"][i])}), **r})
    return recs
