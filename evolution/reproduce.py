"""The whole report with one command: evolve every behaviour, compose, evaluate, render, report.

``reproduce(out)`` runs every task's recipe (evolution.recipes: what ``dogevo evolve TASK`` runs,
each from its own fixed starting genome), then the shipped compositions on the behaviours it just
evolved (tuning inside them as the compositions' [tuned] recipes say), measures every behaviour on
64 held-out drawn starts, writes a video of every behaviour and composition on its evaluation
conditions, the figures, and ``out/report.md``. Every run resumes where it stopped (``evolve
--resume``), so a killed ``reproduce`` picks up where it was, and every measurement is kept in
``out/rows/`` with the digests of what it measured, so that it is made once. The land and
water halves share nothing until the report: ``part`` runs one of them. ``quick=True`` does the
same at toy sizes (population 4, one generation, a 4-unit network from neutral, episodes of 0.4 s,
two drawn starts, small videos) in a few minutes.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass, replace

from .config import EvolveConfig
from .files import atomic_write_text
from .recipes import recipe


@dataclass(frozen=True)
class Experiment:
    """One behaviour's evolution: ``stages`` of (generations, EvolveConfig overrides); the first
    starts from ``init`` ("neutral" or a genome under evolution/behaviours/), every later one
    restarts around the previous stage's best genome with a fresh population."""

    task: str
    population: int
    stages: tuple  # ((generations, {field: value}), ...)
    init: str = "neutral"

    @property
    def generations(self) -> int:
        return sum(g for g, _ in self.stages)


def from_recipe(task: str) -> Experiment:
    """The task's recipe (evolution.recipes: what ``dogevo evolve TASK`` runs) as one stage."""
    opts = recipe(task)
    if not opts:
        raise ValueError(f"reproduce: task {task!r} has no recipe")
    population, generations = opts.pop("population"), opts.pop("generations")
    return Experiment(task, population, ((generations, opts),), init=opts.pop("init", "neutral"))


# every task's recipe, in the report's order; each starts from its own fixed genome (no experiment
# starts from another's result, so a seed's runs are independent of one another)
ORDER = ("stand", "stand-up", "walk", "walk-to-light", "follow-light", "swim", "swim-left", "swim-right",
         "swim-to-light", "swim-follow-light")
EXPERIMENTS = tuple(from_recipe(t) for t in ORDER)
# toy sizes: a 4-unit network (so every experiment starts from neutral), episodes of 0.4 s, a few starts
QUICK = dict(population=4, generations=1, hidden=(4,), episode_s=0.4, init="neutral", train_starts=2,
             validation_starts=2, candidates=1)


def stage_dirs(e: Experiment, runs_dir: str) -> list:
    """Run directories of the stages; the last is runs_dir/TASK, which compositions start from."""
    n = len(e.stages)
    return [os.path.join(runs_dir, e.task if k == n - 1 else f"{e.task}.stage{k + 1}") for k in range(n)]


def experiment_configs(e: Experiment, runs_dir: str, quick: bool, seed: int = 0, arch: str | None = None) -> list:
    """One EvolveConfig per stage (quick: every stage at toy sizes)."""
    dirs, cfgs = stage_dirs(e, runs_dir), []
    for k, (gens, opts) in enumerate(e.stages):
        init = dirs[k - 1] if k > 0 else e.init
        cfg = EvolveConfig(task=e.task, population=e.population, generations=gens, seed=seed + k, arch=arch,
                           init=init, **opts)
        cfgs.append(replace(cfg, **QUICK) if quick else cfg)
    return cfgs


_STARTS = ("train_starts", "validation_starts")  # the toy run caps these, a recipe's and each stage's


def _tuning(r, quick: bool, seed: int):
    """A composition's tuning recipe as reproduce runs it: seeds offset by ``seed``; toy sizes if quick."""
    r = replace(r, seed=seed + r.seed, then=tuple(replace(st, seed=seed + st.seed) for st in r.then))
    if quick:
        def small(x):  # a recipe's or a stage's starts, at most the toy run's (a stage's None: the recipe's)
            return replace(x, **{k: min(getattr(x, k), QUICK[k]) for k in _STARTS if getattr(x, k) is not None})

        r = small(replace(r, population=4, generations=1,
                          then=tuple(small(replace(st, generations=1)) for st in r.then)))
    return r


def _tuning_dirs(r, d: str) -> list:
    """Run directories of a tuning's stages (evolution.composition.tune.tune_recipe's layout)."""
    n = len(r.stages())
    return [d] if n == 1 else [os.path.join(d, f"stage-{k + 1}") for k in range(n)]


def _generations_done(d: str, gens: int) -> int:
    """Generations already run in the stage directory d: all once it has a summary, else its log's lines."""
    if os.path.exists(os.path.join(d, "summary.json")):
        return gens
    path = os.path.join(d, "log.jsonl")
    if not os.path.exists(path):
        return 0
    with open(path, encoding="utf-8") as f:
        return min(sum(1 for line in f if line.strip()), gens)


PARTS = ("land", "water")


def _in_part(task: str, part) -> bool:
    from .tasks import get_task

    return part is None or get_task(task).env == part


def _compositions(part) -> list:
    from .composition.compose import load_composition

    # in this order: a composition may name a behaviour file tuned inside one before it (tuned_files)
    return [n for n in ("land-to-light", "land", "water") if part is None or load_composition(n).env == part]


def plan(out: str, quick: bool = False, seed: int = 0, arch: str | None = None, part=None) -> list:
    """Every evolution stage reproduce runs (of ``part``'s tasks and composition only, if given), in
    order, the behaviours' then the compositions' tunings: (label, run directory, generations,
    simulated dog-seconds per generation: population x training conditions x episode), the last as
    the measure of work for the progress bar."""
    from .composition.compose import load_composition
    from .tasks import get_task

    runs, rows = os.path.join(out, "runs"), []
    for e in [e for e in EXPERIMENTS if _in_part(e.task, part)]:
        cfgs, dirs = experiment_configs(e, runs, quick, seed, arch), stage_dirs(e, runs)
        task = get_task(e.task)
        for k, (c, d) in enumerate(zip(cfgs, dirs)):
            work = c.population * (c.train_starts or len(task.train)) * (c.episode_s or task.duration_s)
            rows.append((f"{e.task} {k + 1}/{len(cfgs)}", d, c.generations, work))
    for name in _compositions(part):
        comp = load_composition(name)
        for r in comp.tuned:
            r = _tuning(r, quick, seed)
            dirs = _tuning_dirs(r, os.path.join(runs, f"compose-{name}-{r.behaviour}"))
            episode = 2 * QUICK["episode_s"] if quick else comp.duration_s
            rows += [(f"{name}: tune {r.behaviour} {k + 1}/{len(dirs)}", d, st.generations,
                      r.population * (r.stage_options(st)["train_starts"] or len(comp.train)) * episode)
                     for k, (st, d) in enumerate(zip(r.stages(), dirs))]
    return rows


def status(out: str, quick: bool = False, seed: int = 0, part=None) -> dict:
    """Where a reproduce run in ``out`` stands, from its files alone (nothing is run): every stage of
    the plan with its generations done, the finished stages' success rates on their evaluation
    conditions and wall times, and the share of the planned work (simulated dog-seconds) done."""
    rows, done, total = [], 0.0, 0.0
    for label, d, gens, work in plan(out, quick, seed, part=part):
        g = _generations_done(d, gens)
        row = {"stage": label, "generations": gens, "done": g, "dir": d}
        path = os.path.join(d, "summary.json")
        if os.path.exists(path):
            with open(path, encoding="utf-8") as f:
                summary = json.load(f)
            row["success_rate"], row["wall_s"] = summary.get("success_rate"), summary.get("wall_s")
            if summary.get("stopped_early"):  # its recipe's stop_success met on validation starts
                row["stopped_at"] = summary["generations"]
        rows.append(row)
        done, total = done + g * work, total + gens * work
    return {"stages": rows, "work_done": done, "work_total": total, "fraction": done / total if total else 1.0,
            "report": os.path.exists(os.path.join(out, "report.md"))}


def _plain(x):
    """JSON's view of x (numpy scalars as Python numbers), so that a row read back equals one just made."""
    return json.loads(json.dumps(x, default=lambda v: v.item() if hasattr(v, "item") else str(v)))


def _digest(path: str) -> str:
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def _definition(x) -> str:
    """SHA-256 of a task's or composition's definition (its frozen dataclass's repr: conditions,
    rules, episode), so that a measurement is made again once what it measures is changed."""
    return hashlib.sha256(repr(x).encode()).hexdigest()


def _cached(path: str, key: dict, make) -> dict:
    """The row in ``path`` if it was made with ``key`` (the seed, the sizes, the genomes' and the
    definitions' digests), else ``make()``, written there: a measurement is made once, by whichever
    process (a --part run or the whole) gets there first, and a rerun after a new evolution or a
    changed task or composition makes it again."""
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            kept = json.load(f)
        if kept.get("key") == key:
            return kept["row"]
    row = _plain(make())
    atomic_write_text(path, json.dumps({"key": key, "row": row}, indent=1))
    return row


def reproduce(out: str, quick: bool = False, seed: int = 0, arch: str | None = None, log=print, progress=None,
              part=None) -> dict:
    """``progress(done, total, label)``, if given, is called at the start and after every generation
    of every evolution and tuning, with generations counted over the whole run (resumes included).
    ``part`` ("land" or "water") evolves, tunes, measures and renders only that half's behaviours
    and composition, and writes no report: two processes or machines can share the work on the
    same DIR (its run directories are disjoint), then a run without ``part`` finds them done and
    writes the report (on one 2-core machine two halves at once gain nothing measurable:
    benchmarks/bench_parts)."""
    if part is not None and part not in PARTS:
        raise ValueError(f"reproduce: part must be one of {', '.join(PARTS)}, not {part!r}")
    from renders import figures as F
    from renders.video import write_video

    from .behaviours import behaviour_path, load_behaviour
    from .composition.compose import Composer, load_composition
    from .composition.tune import tune_recipe
    from .measure import measure_behaviour, measure_composition
    from .replay import collect_worlds, record_worlds
    from .reproduce_report import report_markdown, write_index_page
    from .run import evolve

    t0 = time.perf_counter()
    runs, videos, figs, kept = (os.path.join(out, d) for d in ("runs", "videos", "figures", "rows"))
    for d in (runs, videos, figs, kept):
        os.makedirs(d, exist_ok=True)
    # VP9 in WebM (browsers play it; index.html links it), at 640x360: VP9 encodes at 3-9 frames/s at 1280x720
    size = dict(width=320, height=180, fps=10.0) if quick else dict(width=640, height=360)
    n_drawn = 4 if quick else 64  # drawn held-out starts each behaviour is measured on
    stages = plan(out, quick, seed, arch, part)
    total = sum(g * work for _, _, g, work in stages)
    count = [sum(_generations_done(d, g) * work for _, d, g, work in stages)]
    cost = {d: (lab, work) for lab, d, _, work in stages}
    sizes = {"seed": seed, "quick": quick, "starts": n_drawn}

    def ticker(label, work):
        def tick(_m):
            count[0] += work
            if progress:
                progress(count[0], total, label)
        return tick

    if progress:
        progress(count[0], total, "starting")
    rows = []
    for k, e in enumerate(EXPERIMENTS):
        if not _in_part(e.task, part):
            continue
        cfgs, dirs = experiment_configs(e, runs, quick, seed, arch), stage_dirs(e, runs)
        cfg, run_dir = cfgs[-1], dirs[-1]
        done = os.path.exists(os.path.join(run_dir, "summary.json"))
        log(f"[{k + 1}/{len(EXPERIMENTS)}] {e.task}: {'already done' if done else 'evolving'} "
            f"(population {cfg.population}, {sum(c.generations for c in cfgs)} generations in {len(cfgs)} "
            f"stage(s), from {e.init})")
        summaries = []
        for c, d in zip(cfgs, dirs):
            if os.path.exists(os.path.join(d, "summary.json")):
                with open(os.path.join(d, "summary.json"), encoding="utf-8") as f:
                    s = json.load(f)
            else:
                s = evolve(c, d, resume=os.path.exists(os.path.join(d, "checkpoint.npz")), progress=ticker(*cost[d]))
                count[0] += (c.generations - s["generations"]) * cost[d][1]  # an early stop's skipped work
            summaries.append(s)

        task, spec, genome = load_behaviour(run_dir)
        if quick:
            task = replace(task, duration_s=cfg.episode_s)

        def measured(e=e, cfg=cfg, run_dir=run_dir, summaries=summaries, task=task, spec=spec, genome=genome):
            s = summaries[-1]
            recs = record_worlds(task, spec, genome[None], task.evaluate)
            drawn = measure_behaviour((task, spec, genome), n_drawn, seed=seed)
            video = write_video(recs, os.path.join(videos, f"{e.task}.webm"),
                                title=f"{e.task}: evaluation conditions",
                                labels=[f"condition {i + 1}" for i in range(len(recs))], **size)
            fig_dir = os.path.join(figs, e.task)
            os.makedirs(fig_dir, exist_ok=True)
            written = F.fig_fitness(os.path.join(run_dir, "log.jsonl"), fig_dir) + F.fig_trajectories(recs, fig_dir)
            written += F.fig_cpg(F.light_on_the_right(recs), fig_dir) + F.fig_gait(recs[0], fig_dir)
            if e.task == "stand-up":
                written += F.fig_tilt(recs[0], fig_dir)
            return {"task": e.task, "population": cfg.population,
                    "generations": sum(x["generations"] for x in summaries), "stages": len(summaries),
                    "init": e.init, "wall_s": sum(x["wall_s"] for x in summaries),
                    "success_rate": s["success_rate"], "dog_steps_per_s": s["dog_steps_per_s"],
                    "video": os.path.relpath(video, out),
                    "drawn": {k: drawn[k] for k in ("success_rate", "success_ci", "successes", "starts")},
                    "figures": [os.path.relpath(p, out) for p in written if p.endswith(".png")]}

        key = dict(sizes, genome=_digest(behaviour_path(run_dir)), task=_definition(task))
        rows.append(_cached(os.path.join(kept, f"{e.task}.json"), key, measured))
    comps, tuning_s = [], 0.0
    tuned_files = {}  # a shipped file tuned inside an earlier composition -> the genome this run tuned
    for name in _compositions(part):
        comp = load_composition(name)
        shipped = dict(comp.behaviours)
        recipes = {r.behaviour: r for r in comp.tuned}
        comp = replace(comp, behaviours=tuple((b, os.path.join(runs, recipes[b].start if b in recipes else
                                                               tuned_files.get(src, src)))
                                              for b, src in comp.behaviours))
        if quick:
            comp = replace(comp, duration_s=2 * QUICK["episode_s"])
        for r in comp.tuned:  # tuned inside the composition, from the ones just evolved (mapped above)
            d = os.path.join(runs, f"compose-{name}-{r.behaviour}")
            if not os.path.exists(os.path.join(d, "summary.json")):
                log(f"composition {name}: tuning {r.behaviour} inside it (from {r.start}, "
                    f"{len(r.stages())} stage(s))")
                r = _tuning(r, quick, seed)
                work = cost[_tuning_dirs(r, d)[0]][1]  # every stage of a tuning costs the same per generation
                tune_recipe(comp, r, d, resume=True, start=dict(comp.behaviours)[r.behaviour],  # mapped above
                            progress=ticker(f"{name}: tune {r.behaviour}", work))
            tuning_s += _tuning_wall(d)
            comp = replace(comp, behaviours=tuple((b, os.path.join(d, "best.npz") if b == r.behaviour else src)
                                                  for b, src in comp.behaviours))
            tuned_files[shipped[r.behaviour]] = os.path.join(d, "best.npz")
        log(f"composition {name}: {' + '.join(b for b, _ in comp.behaviours)}")

        def measured(name=name, comp=comp):
            composer = Composer(comp)
            frames, keep = collect_worlds(composer.ev)
            res = composer.run(on_step=keep)
            video = write_video(frames(), os.path.join(videos, f"compose-{name}.webm"), title=f"composition {name}",
                                labels=[" > ".join(b for b, _ in o["behaviours"]) for o in res], **size)
            drawn = measure_composition(comp, n_drawn, seed=seed)
            return {"name": name, "success_rate": sum(o["success"] for o in res) / len(res),
                    "conditions": res, "video": os.path.relpath(video, out),
                    "drawn": {k: drawn[k] for k in ("success_rate", "success_ci", "successes", "starts")}}

        key = dict(sizes, genomes={b: _digest(behaviour_path(src)) for b, src in comp.behaviours},
                   composition=_definition(comp))
        comps.append(_cached(os.path.join(kept, f"compose-{name}.json"), key, measured))
    wall = time.perf_counter() - t0
    if part is not None:
        log(f"{part}: every evolution, tuning and measurement done; run reproduce without --part for the report")
        return {"part": part, "wall_s": round(wall, 1)}
    compute = sum(r["wall_s"] for r in rows) + tuning_s
    report = report_markdown(rows, comps, quick, seed, wall, compute, status(out, quick, seed)["stages"])
    atomic_write_text(os.path.join(out, "report.md"), report)
    write_index_page(out, rows, comps, quick, seed)
    result = {"experiments": rows, "compositions": comps, "wall_s": round(wall, 1),
              "evolution_and_tuning_s": round(compute, 1)}
    atomic_write_text(os.path.join(out, "report.json"), json.dumps(result, indent=1, default=str))
    return result


def _tuning_wall(d: str) -> float:
    """Wall seconds of a composition tuning in d (summed over its stages, resumes included)."""
    stages = sorted(x for x in os.listdir(d) if x.startswith("stage-")) if os.path.isdir(d) else []
    total = 0.0
    for sub in [os.path.join(d, x) for x in stages] or [d]:
        path = os.path.join(sub, "summary.json")
        if os.path.exists(path):
            with open(path, encoding="utf-8") as f:
                total += json.load(f)["wall_s"]
    return total


