"""The whole report with one command: evolve every behaviour, compose, evaluate, render, report.

``reproduce(out)`` runs the EXPERIMENTS in order (each starts from the behaviour named in ``init``,
as the report builds behaviours on one another), then the shipped compositions on the behaviours
it just evolved, writes a video of every behaviour and composition on its evaluation conditions,
the figures, and ``out/report.md``. Every run resumes where it stopped (``evolve --resume``), so a
killed ``reproduce`` picks up where it was. ``quick=True`` does the same at toy sizes (population
4, one generation, a 4-unit network, episodes of 0.4 s, small videos) in a few minutes.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, replace

from .config import EvolveConfig


@dataclass(frozen=True)
class Experiment:
    task: str
    population: int
    generations: int
    init: str = "neutral"  # "neutral" or the task whose result this one starts from


EXPERIMENTS = (
    Experiment("stand-up", 64, 40),
    Experiment("walk", 64, 40),
    Experiment("walk-to-light", 64, 20, init="walk"),
    Experiment("follow-light", 64, 10, init="walk-to-light"),
    Experiment("swim", 64, 20),
    Experiment("swim-to-light", 64, 15, init="swim"),
    Experiment("swim-left", 64, 8, init="swim-to-light"),
    Experiment("swim-right", 64, 8, init="swim-to-light"),
    Experiment("swim-follow-light", 64, 8, init="swim-to-light"),
)
QUICK = dict(population=4, generations=1, hidden=(4,), episode_s=0.4)


def _atomic(path, text):
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)


def experiment_config(e: Experiment, runs_dir: str, quick: bool, seed: int = 0, arch: str = "cpu") -> EvolveConfig:
    init = e.init if e.init == "neutral" else os.path.join(runs_dir, e.init)
    cfg = EvolveConfig(task=e.task, population=e.population, generations=e.generations, seed=seed, arch=arch,
                       init=init)
    return replace(cfg, **QUICK) if quick else cfg


def reproduce(out: str, quick: bool = False, seed: int = 0, arch: str = "cpu", log=print) -> dict:
    from renders import figures as F
    from renders.recording import collect_worlds, record_worlds
    from renders.video import write_video

    from .behaviours import load_behaviour
    from .compose import Composer, load_composition
    from .run import evolve

    t0 = time.perf_counter()
    runs, videos, figs = (os.path.join(out, d) for d in ("runs", "videos", "figures"))
    for d in (runs, videos, figs):
        os.makedirs(d, exist_ok=True)
    size = dict(width=320, height=180, fps=10.0) if quick else {}
    rows = []
    for k, e in enumerate(EXPERIMENTS):
        cfg = experiment_config(e, runs, quick, seed, arch)
        run_dir = os.path.join(runs, e.task)
        done = os.path.exists(os.path.join(run_dir, "summary.json"))
        log(f"[{k + 1}/{len(EXPERIMENTS)}] {e.task}: {'already done' if done else 'evolving'} "
            f"(population {cfg.population}, {cfg.generations} generations, from {e.init})")
        if done:
            with open(os.path.join(run_dir, "summary.json"), encoding="utf-8") as f:
                s = json.load(f)
        else:
            s = evolve(cfg, run_dir, resume=os.path.exists(os.path.join(run_dir, "checkpoint.npz")))
        task, spec, genome = load_behaviour(run_dir)
        if quick:
            task = replace(task, duration_s=cfg.episode_s)
        recs = record_worlds(task, spec, genome[None], task.evaluate)
        video = write_video(recs, os.path.join(videos, f"{e.task}.mp4"), title=f"{e.task}: evaluation conditions",
                            labels=[f"condition {i + 1}" for i in range(len(recs))], **size)
        fig_dir = os.path.join(figs, e.task)
        os.makedirs(fig_dir, exist_ok=True)
        written = F.fig_fitness(os.path.join(run_dir, "log.jsonl"), fig_dir) + F.fig_trajectories(recs, fig_dir)
        written += F.fig_cpg(F.light_on_the_right(recs), fig_dir) + F.fig_gait(recs[0], fig_dir)
        if e.task == "stand-up":
            written += F.fig_tilt(recs[0], fig_dir)
        rows.append({"task": e.task, "population": cfg.population, "generations": cfg.generations,
                     "init": e.init, "wall_s": s["wall_s"], "success_rate": s["success_rate"],
                     "dog_steps_per_s": s["dog_steps_per_s"], "video": os.path.relpath(video, out),
                     "figures": [os.path.relpath(p, out) for p in written if p.endswith(".png")]})
    comps = []
    for name in ("land", "water"):
        comp = load_composition(name)
        comp = replace(comp, behaviours=tuple((b, os.path.join(runs, src)) for b, src in comp.behaviours))
        if quick:
            comp = replace(comp, duration_s=2 * QUICK["episode_s"])
        log(f"composition {name}: {' + '.join(b for b, _ in comp.behaviours)}")
        composer = Composer(comp)
        frames, keep = collect_worlds(composer.ev)
        res = composer.run(on_step=keep)
        video = write_video(frames(), os.path.join(videos, f"compose-{name}.mp4"), title=f"composition {name}",
                            labels=[" > ".join(b for b, _ in o["behaviours"]) for o in res], **size)
        comps.append({"name": name, "success_rate": sum(o["success"] for o in res) / len(res),
                      "conditions": res, "video": os.path.relpath(video, out)})
    wall = time.perf_counter() - t0
    report = _report(rows, comps, quick, seed, wall)
    _atomic(os.path.join(out, "report.md"), report)
    result = {"experiments": rows, "compositions": comps, "wall_s": round(wall, 1)}
    _atomic(os.path.join(out, "report.json"), json.dumps(result, indent=1, default=str))
    return result


def _report(rows, comps, quick, seed, wall) -> str:
    cmd = f"dogevo reproduce --out DIR{' --quick' if quick else ''}{f' --seed {seed}' if seed else ''}"
    lines = ["# The report, reproduced", "",
             f"Command: `{cmd}`; wall time {wall / 60:.1f} min on this machine"
             f"{' (quick: toy sizes, not results)' if quick else ''}.", "",
             "## Behaviours (evaluation conditions, never trained on)", "",
             "| task | population | generations | starts from | wall time | success | dog-steps/s | video |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['task']} | {r['population']} | {r['generations']} | {r['init']} | "
                     f"{r['wall_s'] / 60:.1f} min | {100 * r['success_rate']:.0f}% | {r['dog_steps_per_s']:,} | "
                     f"[{os.path.basename(r['video'])}]({r['video']}) |")
    lines += ["", "## Compositions", "", "| composition | success | behaviours used per condition | video |",
              "|---|---|---|---|"]
    for c in comps:
        seqs = "; ".join(" > ".join(b for b, _ in o["behaviours"]) for o in c["conditions"])
        lines.append(f"| {c['name']} | {100 * c['success_rate']:.0f}% | {seqs} | "
                     f"[{os.path.basename(c['video'])}]({c['video']}) |")
    lines += ["", "## Figures", ""]
    for r in rows:
        for p in r["figures"]:
            lines.append(f"![{r['task']}: {os.path.basename(p)[:-4]}]({p})")
    return "\n".join(lines) + "\n"
