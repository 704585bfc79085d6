"""Physics and controller ablations: re-evaluate a behaviour, or evolve afresh, under a grid of
variants, K seeds per cell, as worlds of one batch wherever the variant is a per-world parameter.

Switches (``--grid NAME=V1,V2,...``):

    per world (one batch):  buoyancy on|off, drag X (pressure and skin friction, x the default),
                            pressure_drag X, skin_friction X, air_drag X, water_density KG_M3,
                            ground_friction X (x the model's), gravity M_S2, limits on|off|X (X: every
                            joint range's half-width times X about its centre),
                            self_collision on|off, motor_strength X (servo gain and torque limit)
    per batch:              timestep S, iterations N (PGS), sweeps N (symplectic fixed point),
                            gait trot|pace|bound|walk|gallop, feedback 0..1 (CPG load feedback),
                            lift X (the CPG's swing lift gain), oscillator hopf|sine (the Hopf CPG or
                            a plain sine generator, dog.cpg.sine_step)

Seeds: seed k perturbs every start with its own joint jitter (seeds of the task's evaluation
conditions + 1000 k) when re-evaluating; it is the optimiser's seed when evolving.
"""

from __future__ import annotations

import csv
import itertools
import json
import os
from dataclasses import dataclass, replace

import numpy as np

from dog.cpg import GAITS, OSCILLATORS, CPGParams

from .evaluate import Evaluator
from .tasks import Task

METRICS = ("success", "fell", "final_distance", "min_distance", "mean_distance", "distance", "forward",
           "heading_change_deg", "afloat", "stood", "time_to_stand_s")
PRIMARY = {"F1": "time_to_stand_s", "F2": "final_distance", "F3": "final_distance"}


@dataclass(frozen=True)
class Switch:
    level: str  # "world", "fluid" or "batch"
    kind: str  # "onoff", "float", "int", "gait", "oscillator", "limits"
    doc: str


SWITCHES = {
    "buoyancy": Switch("fluid", "onoff", "buoyancy on or off"),
    "drag": Switch("fluid", "float", "pressure drag and skin friction, times the default"),
    "pressure_drag": Switch("fluid", "float", "pressure drag, times the default"),
    "skin_friction": Switch("fluid", "float", "skin friction, times the default"),
    "air_drag": Switch("fluid", "float", "drag on the dry part, times the default"),
    "water_density": Switch("fluid", "float", "water density, kg/m^3"),
    "ground_friction": Switch("world", "float", "ground and contact friction, times the model's"),
    "gravity": Switch("world", "float", "gravity, m/s^2 (downwards)"),
    "limits": Switch("world", "limits", "joint limits on, off, or a factor X on every range about its centre"),
    "self_collision": Switch("world", "onoff", "collisions between the dog's own parts"),
    "motor_strength": Switch("world", "float", "servo gain and torque limit, times the model's"),
    "timestep": Switch("batch", "float", "physics timestep, s"),
    "iterations": Switch("batch", "int", "PGS iterations"),
    "sweeps": Switch("batch", "int", "fixed-point sweeps of the symplectic step"),
    "gait": Switch("batch", "gait", "CPG coupling: " + ", ".join(GAITS)),
    "feedback": Switch("batch", "float", "CPG load feedback, 0 to 1"),
    "lift": Switch("batch", "float", "CPG swing lift gain"),
    "oscillator": Switch("batch", "oscillator", "the Hopf CPG or a plain sine generator: " + ", ".join(OSCILLATORS)),
}


class AblationError(ValueError):
    pass


def parse_grid(specs) -> list:
    """["buoyancy=on,off", "drag=0,1"] -> [("buoyancy", [1.0, 0.0]), ("drag", [0.0, 1.0])]."""
    grid = []
    for spec in specs:
        name, _, values = str(spec).partition("=")
        name = name.strip()
        if name not in SWITCHES:
            raise AblationError(f"--grid {spec!r}: unknown switch {name!r}; switches: {', '.join(SWITCHES)}")
        if not values:
            raise AblationError(f"--grid {spec!r}: give values, e.g. {name}=a,b")
        sw, out = SWITCHES[name], []
        for v in values.split(","):
            v = v.strip()
            try:
                if sw.kind == "onoff":
                    if v not in ("on", "off"):
                        raise ValueError
                    out.append(1.0 if v == "on" else 0.0)
                elif sw.kind == "limits":
                    x = 1.0 if v == "on" else 0.0 if v == "off" else float(v)
                    if not np.isfinite(x) or x < 0:
                        raise ValueError
                    out.append(x)
                elif sw.kind in ("gait", "oscillator"):
                    if v not in (GAITS if sw.kind == "gait" else OSCILLATORS):
                        raise ValueError
                    out.append(v)
                elif sw.kind == "int":
                    out.append(int(v))
                else:
                    x = float(v)
                    if not np.isfinite(x) or x < 0:
                        raise ValueError
                    out.append(x)
            except ValueError:
                want = {"onoff": "on or off", "gait": "one of " + ", ".join(GAITS), "int": "an integer",
                        "oscillator": "one of " + ", ".join(OSCILLATORS), "limits": "on, off or a number >= 0"}
                raise AblationError(f"--grid {spec!r}: {v!r} is not {want.get(sw.kind, 'a number >= 0')}") from None
        if name in [g[0] for g in grid]:
            raise AblationError(f"--grid: {name} given twice")
        grid.append((name, out))
    if not grid:
        raise AblationError("ablate: give at least one --grid NAME=V1,V2")
    return grid


def check_grid(task: Task, grid) -> None:
    """Water switches need a water task."""
    wet = [n for n, _ in grid if SWITCHES[n].level == "fluid"]
    if wet and task.env != "water":
        raise AblationError(f"task {task.name} is on land: {', '.join(wet)} only apply in water")


def cells(grid) -> list:
    names = [g[0] for g in grid]
    return [dict(zip(names, combo)) for combo in itertools.product(*[g[1] for g in grid])]


def label(cell) -> str:
    def fmt(k, v):
        if SWITCHES[k].kind == "onoff" or (SWITCHES[k].kind == "limits" and v in (0.0, 1.0)):
            return f"{k}={'on' if v else 'off'}"
        return f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"

    return " ".join(fmt(k, v) for k, v in cell.items())


def batch_key(cell):
    return tuple(sorted((k, v) for k, v in cell.items() if SWITCHES[k].level == "batch"))


def worlds_options(task: Task, batch: dict) -> dict:
    cpg = CPGParams(gait=batch.get("gait", task.gait), feedback=float(batch.get("feedback", task.cpg_feedback)),
                    lift=float(batch.get("lift", CPGParams().lift)),
                    oscillator=batch.get("oscillator", "hopf"))
    opts = {"cpg": cpg}
    if "timestep" in batch:
        opts["timestep"] = float(batch["timestep"])
    sim = {k: int(batch[k]) for k in ("iterations", "sweeps") if k in batch}
    if sim:
        opts["sim_options"] = sim
    return opts


class PhysicsHooks:
    """Evaluator hooks that give world w the physics of ``world_cells[w]`` after every reset."""

    def __init__(self, world_cells):
        self.world_cells = list(world_cells)

    def start(self, ev):
        sim, m, W = ev.worlds.sim, ev.worlds.model, ev.worlds.n_worlds
        cellw = self.world_cells + [self.world_cells[-1]] * (W - len(self.world_cells))  # padding worlds

        def col(name, default):
            return np.array([float(c.get(name, default)) for c in cellw])

        g = col("gravity", -float(m.gravity[2]))
        # the start's own physics (drawn starts vary it), times the variant's factors
        ev.apply_physics(scale={"friction": col("ground_friction", 1), "motor_strength": col("motor_strength", 1)})
        sim.set_world_params(gravity=np.stack([np.zeros(W), np.zeros(W), -g], 1), limits=col("limits", 1),
                             self_collision=col("self_collision", 1))
        if ev.water is not None:
            drag = col("drag", 1.0)
            density = np.array([float(c["water_density"]) if "water_density" in c else d
                                for c, d in zip(cellw, ev.physics["water_density"])])
            sim.set_fluid_params(density=density, buoyancy=col("buoyancy", 1),
                                 pressure_drag=drag * col("pressure_drag", 1),
                                 skin_friction=drag * col("skin_friction", 1), air_drag=col("air_drag", 1))

    def before(self, ev):
        pass

    def after_control(self, worlds):
        pass


def _seeded(conds, k):
    return tuple(replace(c, seed=c.seed + 1000 * k, jitter_deg=c.jitter_deg or 2.0) if k else c for c in conds)


def _starts(task, k, starts):
    """Seed k's starts: ``starts`` drawn from the task's distribution (held-out stream, seed k), or
    with ``starts`` 0 its named evaluation conditions, re-jittered for k > 0."""
    if starts:
        from .starts import draw

        return draw(task, starts, seed=k, stream="test")
    return _seeded(task.evaluate, k)


def ablate_behaviour(task, spec, genome, grid, seeds: int = 1, progress=None, starts: int = 0) -> list:
    """Re-evaluate one genome under every cell x seed on the task's evaluation conditions, or on
    ``starts`` starts drawn for each seed (every cell sees the same draws). Rows: cell values, seed,
    condition, and the outcome metrics."""
    rows = []
    all_cells = cells(grid)
    groups = {}
    for c in all_cells:
        groups.setdefault(batch_key(c), []).append(c)
    for key, group in groups.items():
        conds, world_cells, tags = [], [], []
        for c in group:
            for k in range(seeds):
                for j, cond in enumerate(_starts(task, k, starts)):
                    conds.append(cond)
                    world_cells.append(c)
                    tags.append((c, k, j))
        ev = Evaluator(task, 1, spec, conditions=tuple(conds), worlds_options=worlds_options(task, dict(key)))
        hooks = PhysicsHooks(world_cells)
        acc = ev.run(np.asarray(genome)[None], hooks=hooks)
        from .evaluate import outcome

        q, failed = ev.worlds.sim.qpos(), ev.worlds.sim.failed()
        for w, (c, k, j) in enumerate(tags):
            m = outcome(task, acc[w], ev.start_q[w], q[w], failed[w])
            rows.append({**{n: c[n] for n in c}, "seed": k, "condition": j, **{x: m[x] for x in METRICS}})
        if progress:
            progress(len(group) * seeds)
    return rows


def ablate_evolve(task, spec, grid, seeds, population, generations, make_opt, progress=None) -> list:
    """Evolve afresh under every cell x seed: one optimiser each, all populations of a batch group
    evaluated together; then each best on the evaluation conditions under its own variant."""
    from .evaluate import outcome

    rows = []
    groups = {}
    for c in cells(grid):
        groups.setdefault(batch_key(c), []).append(c)
    for key, group in groups.items():
        runs = [(c, k, make_opt(k)) for c in group for k in range(seeds)]
        n_ask = max(len(o.ask()) if o.generation == 0 else o.pop_size for _, _, o in runs)
        opts = worlds_options(task, dict(key))
        ev = Evaluator(task, n_ask * len(runs), spec, worlds_options=opts)
        sizes = None
        for _ in range(generations):
            Xs = [o.ask() for _, _, o in runs]
            sizes = [len(X) for X in Xs]
            X = np.concatenate(Xs)
            world_cells = [c for (c, _, _), n in zip(runs, sizes) for _ in range(n * ev.n_cond)]
            acc = ev.run(X, hooks=PhysicsHooks(world_cells))
            failed = ev.worlds.sim.failed()[: len(X) * ev.n_cond]
            f = np.where(failed, np.nan, acc[:, 0]).reshape(len(X), ev.n_cond).mean(axis=1)
            start = 0
            for (_, _, o), Xi, n in zip(runs, Xs, sizes):
                o.tell(Xi, f[start:start + n])
                start += n
            if progress:
                progress(1)
        final = Evaluator(task, len(runs), spec, conditions="evaluate", worlds_options=opts)
        bests = np.array([o.best[0] for _, _, o in runs])
        world_cells = [c for c, _, _ in runs for _ in range(final.n_cond)]
        acc = final.run(bests, hooks=PhysicsHooks(world_cells))
        q, failed = final.worlds.sim.qpos(), final.worlds.sim.failed()
        for r, (c, k, o) in enumerate(runs):
            for j in range(final.n_cond):
                w = r * final.n_cond + j
                m = outcome(task, acc[w], final.start_q[w], q[w], failed[w])
                rows.append({**{n: c[n] for n in c}, "seed": k, "condition": j, "best_fitness": o.best[1],
                             **{x: m[x] for x in METRICS}})
    return rows


def summarise(rows, grid, metric) -> list:
    """Per cell: n, the success rate with its Wilson 95% interval (``success_ci``: low, high; a
    proportion), and the metric's mean with a 95% t interval (``METRIC_ci95``: the half-width),
    over seeds x starts."""
    from scipy import stats

    from .starts import wilson

    names = [g[0] for g in grid]
    out = []
    for c in cells(grid):
        sel = [r for r in rows if all(r[n] == c[n] for n in names)]
        stats_row = {"cell": label(c), **c, "n": len(sel)}
        ok = [bool(r["success"]) for r in sel]
        stats_row["success"] = float(np.mean(ok)) if ok else float("nan")
        stats_row["success_ci"] = list(wilson(sum(ok), len(ok)))
        v = np.array([float(r[metric]) for r in sel if r[metric] is not None], float)
        m = float(np.mean(v)) if len(v) else float("nan")
        h = float(stats.t.ppf(0.975, len(v) - 1) * np.std(v, ddof=1) / np.sqrt(len(v))) if len(v) > 1 else 0.0
        stats_row[metric], stats_row[f"{metric}_ci95"] = m, h
        out.append(stats_row)
    return out


def write_outputs(out_dir, task, grid, rows, mode: str, what: str) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(out_dir, exist_ok=True)
    metric = PRIMARY[task.fitness]
    if task.name in ("walk", "swim"):
        metric = "forward"
    elif task.name in ("swim-left", "swim-right"):
        metric = "heading_change_deg"
    elif "follow" in task.name:
        metric = "mean_distance"
    keys = list(rows[0].keys())
    tmp = os.path.join(out_dir, f"ablation.csv.tmp{os.getpid()}")
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        wr = csv.DictWriter(f, keys)
        wr.writeheader()
        wr.writerows(rows)
    os.replace(tmp, os.path.join(out_dir, "ablation.csv"))
    summ = summarise(rows, grid, metric)
    md = [f"# Ablation of {what} ({task.name}, {mode})", "",
          f"{len(rows)} episodes over seeds x starts: success with its Wilson 95% interval, {metric} "
          f"as a mean with a 95% t interval.", "",
          f"| variant | n | success (95% CI) | {metric} |", "|---|---|---|---|"]
    for s in summ:
        lo, hi = s["success_ci"]
        md.append(f"| {s['cell']} | {s['n']} | {s['success']:.2f} ({lo:.2f}-{hi:.2f}) | "
                  f"{s[metric]:.3g} ± {s[f'{metric}_ci95']:.2g} |")
    tmp = os.path.join(out_dir, f"ablation.md.tmp{os.getpid()}")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write("\n".join(md) + "\n\n![ablation](ablation.png)\n")
    os.replace(tmp, os.path.join(out_dir, "ablation.md"))
    fig, axes = plt.subplots(1, 2, figsize=(max(6, 1.4 * len(summ) + 2), 3.6), constrained_layout=True)
    x = np.arange(len(summ))
    for ax, key in zip(axes, ("success", metric)):
        y = np.array([s[key] for s in summ])
        if key == "success":
            lo, hi = np.array([s["success_ci"][0] for s in summ]), np.array([s["success_ci"][1] for s in summ])
        else:
            ci = np.array([s[f"{key}_ci95"] for s in summ])
            lo, hi = y - ci, y + ci
        ax.errorbar(x, y, yerr=[np.maximum(y - lo, 0.0), np.maximum(hi - y, 0.0)], fmt="o", capsize=3, color="k")
        ax.set_xticks(x, [s["cell"].replace(" ", "\n") for s in summ], fontsize=7, rotation=30, ha="right")
        if key == "success":
            ax.set_ylim(-0.05, 1.05)  # a rate: its interval is clipped to [0, 1]
        ax.set_ylabel(key)
        ax.grid(alpha=0.3)
    for ext in ("png", "pdf"):
        fig.savefig(os.path.join(out_dir, f"ablation.{ext}"), dpi=150)
    plt.close(fig)
    with open(os.path.join(out_dir, "ablation.json"), "w", encoding="utf-8") as f:
        json.dump({"task": task.name, "mode": mode, "metric": metric, "summary": summ}, f, indent=1)
    return {"metric": metric, "summary": summ}
