"""An evolution run: optimiser + evaluator + files, resumable exactly.

DIR/config.toml     the resolved configuration
DIR/log.jsonl       one JSON object per generation (generation, best, mean, evaluations, elapsed_s)
DIR/checkpoint.npz  the optimiser's whole state after the last finished generation (atomic)
DIR/best.npz        the best genome and what is needed to rebuild its controller
DIR/summary.json    at the end: success on the evaluation conditions, wall time, dog-steps/s (simulated
                    ones: a paused world's are not)
"""

from __future__ import annotations

import fcntl
import json
import os
import time
from dataclasses import replace

import numpy as np

import tiphys
from dog.controller import neutral_genome
from evolution.optim import make_optimizer
from evolution.optim.base import previous_checkpoint

from .arch import on_backend
from .config import EvolveConfig
from .evaluate import build_evaluator, run_task
from .files import atomic_savez, atomic_write_text
from .starts import draw, wilson
from .tasks import get_task


def make_optimizer_for(cfg: EvolveConfig, dim: int):
    kw = dict(seed=cfg.seed, bounds=(-cfg.bound, cfg.bound))
    x0 = start_genome(cfg, dim)
    if cfg.optimizer == "rcga":
        kw.update(pop_size=cfg.population, crossover=cfg.crossover, generation=cfg.generation_model,
                  x0=x0, sigma0=cfg.sigma0, mutation=cfg.mutation, mutation_rate=cfg.mutation_rate,
                  sigma=cfg.mutation_sigma)
    elif cfg.optimizer == "pso":
        kw.update(pop_size=cfg.population, x0=x0, sigma0=cfg.sigma0)
    elif cfg.optimizer == "openai-es":
        kw.update(pop_size=cfg.population, x0=x0, sigma0=cfg.sigma0)
    elif cfg.optimizer == "cma":
        kw.update(pop_size=cfg.population, x0=x0, sigma0=cfg.sigma0, diagonal=cfg.cma_diagonal)
    return make_optimizer(cfg.optimizer, dim, **kw)


def start_genome(cfg: EvolveConfig, dim: int) -> np.ndarray:
    """The centre of the first population (config ``init``), its output layer times
    ``init_output_scale``."""
    g = _init_genome(cfg, dim)
    if cfg.init_output_scale != 1.0:
        a, b = cfg.controller.layers[-2:]
        g = g.copy()
        g[-(a * b + b):] *= cfg.init_output_scale  # the last layer's weights, then its biases
    return g


def _init_genome(cfg: EvolveConfig, dim: int) -> np.ndarray:
    if cfg.init == "neutral":
        return neutral_genome(cfg.controller)
    if cfg.init == "zero":
        return np.zeros(dim)
    from .behaviours import load_behaviour

    _, spec, genome = load_behaviour(cfg.init)
    if spec.hidden != tuple(cfg.hidden):
        raise ValueError(f"init {cfg.init}: its controller has hidden layers {spec.hidden}, this run {cfg.hidden}")
    if spec.interface != cfg.interface:
        raise ValueError(f"init {cfg.init}: its controller's interface is {spec.interface!r}, this run's "
                         f"{cfg.interface!r}")
    return genome


def save_best(path, cfg: EvolveConfig, genome, value):
    atomic_savez(path, genome=np.asarray(genome), value=value, task=cfg.task, hidden=np.asarray(cfg.hidden),
                 gait=get_task(cfg.task).gait, control_dt=get_task(cfg.task).control_dt,
                 motor_strength=cfg.motor_strength, cpg_feedback=cfg.cpg_feedback, interface=cfg.interface)


_LOCKS: dict = {}  # run directory -> its open lock file, held until finish_run (or the process ends)


def lock_run(out: str) -> None:
    """Take ``out``'s lock for this process (again is a no-op) until finish_run; a run directory
    another live process is evolving raises RuntimeError instead of both writing its checkpoint
    and log."""
    key = os.path.realpath(out)
    if key in _LOCKS:
        return
    os.makedirs(out, exist_ok=True)
    f = open(os.path.join(out, ".lock"), "a+", encoding="utf-8")
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        f.seek(0)
        owner = f.read().strip() or "unknown"
        f.close()
        raise RuntimeError(f"{out}: another process (pid {owner}) is evolving this run directory") from None
    # the kernel releases the lock when its holder dies, so a stale .lock file is simply taken over
    f.seek(0)
    f.truncate()
    f.write(str(os.getpid()))
    f.flush()
    _LOCKS[key] = f


def finish_run(out: str, summary: dict) -> dict:
    """Write ``out``'s summary.json (atomically), which marks the run finished, and release its lock."""
    atomic_write_text(os.path.join(out, "summary.json"), json.dumps(summary, indent=1, default=float))
    f = _LOCKS.pop(os.path.realpath(out), None)
    if f is not None:
        f.close()
    return summary


def open_run(opt, out: str, resume: bool):
    """Create and lock ``out`` (lock_run); with ``resume`` load its checkpoint into ``opt`` and cut
    the log back to the generations the checkpoint holds, else start an empty log. Returns
    (checkpoint path, log path, seconds already spent)."""
    lock_run(out)
    ck, log_path = os.path.join(out, "checkpoint.npz"), os.path.join(out, "log.jsonl")
    lines = []
    prev = previous_checkpoint(ck)
    if resume and not os.path.exists(ck) and os.path.exists(prev):  # stopped between save's two renames
        os.replace(prev, ck)
    if resume and os.path.exists(ck):
        opt.load(ck)
        with open(log_path, encoding="utf-8") as f:
            lines = [ln for ln in f.read().splitlines() if ln.strip()][: opt.generation]
        atomic_write_text(log_path, "".join(ln + "\n" for ln in lines))
    elif resume:
        raise FileNotFoundError(f"{ck}: nothing to resume")
    else:
        atomic_write_text(log_path, "")
    return ck, log_path, json.loads(lines[-1])["elapsed_s"] if lines else 0.0


def record_generation(opt, m: dict, elapsed_s: float, ck: str, log_path: str) -> None:
    """Append a generation's line to the log and checkpoint the optimiser (atomically); if the
    checkpoint cannot be written, the log is cut back to what it was, so both stay as before."""
    m["elapsed_s"] = round(elapsed_s, 3)
    line = json.dumps({k: m[k] for k in ("generation", "best", "mean", "evaluations", "elapsed_s")})
    size = os.path.getsize(log_path) if os.path.exists(log_path) else 0
    with open(log_path, "a", encoding="utf-8") as f:
        f.write(line + "\n")
    try:
        opt.save(ck)
    except BaseException:
        with open(log_path, "r+", encoding="utf-8") as f:
            f.truncate(size)
        raise


def evolve(cfg: EvolveConfig, out: str, resume: bool = False, progress=None, ray: dict | None = None) -> dict:
    """Run (or with ``resume`` continue) an evolution into ``out``. ``ray``: None evaluates here;
    a dict of evolution.distributed.RayEvaluator options (address, workers, threads, chunk)
    evaluates each generation on Ray workers, with the same results."""
    cfg = on_backend(cfg)
    spec = cfg.controller
    opt = make_optimizer_for(cfg, spec.genome_length)
    ck, log_path, elapsed0 = open_run(opt, out, resume)
    config_path = os.path.join(out, "config.toml")
    if not (resume and os.path.exists(config_path)):  # a resume never rewrites the run's own configuration
        atomic_write_text(config_path, cfg.to_toml())
    batch = max(len(opt.ask()), getattr(opt, "n_children", 0), cfg.population)
    if ray is None:
        evaluator = build_evaluator(cfg, batch)
    else:
        from .distributed import RayEvaluator

        evaluator = RayEvaluator(cfg, batch, **ray)
    cand = Candidates(os.path.join(out, "candidates.npz"), cfg.candidates, opt.generation)
    t0 = time.perf_counter()
    chosen = None  # (genome, validation report) once an early stop's check passes
    while opt.generation < cfg.generations:
        if early_check_due(cfg, opt.generation):  # before ask: a resume at this generation checks again
            chosen = check_early_stop(cfg, cand, opt, out)
            if chosen is not None:
                break
        X = opt.ask()
        f = evaluator.evaluate(X, generation=opt.generation)
        m = opt.tell(X, f)
        if cfg.validation_starts:  # after tell: the centre has learnt from this generation
            cand.add(opt.generation, X, f, opt.center())
        record_generation(opt, m, elapsed0 + time.perf_counter() - t0, ck, log_path)
        save_best(os.path.join(out, "best.npz"), cfg, *opt.best)
        if progress:
            progress(m)
    wall = elapsed0 + time.perf_counter() - t0
    if ray is not None:
        evaluator.close()
    summary = {"task": cfg.task, "arch": tiphys.runtime.backend.current_arch(), "generations": opt.generation,
               "evaluations": opt.evaluations, "best_fitness": opt.best[1]}
    best = opt.best[0]
    if chosen is not None:
        summary["stopped_early"] = True
    if cfg.validation_starts:
        best, summary["validation"] = chosen or select_on_validation(cfg, cand, opt.best)
        save_best(os.path.join(out, "best.npz"), cfg, best, summary["validation"]["fitness"])
    final = build_evaluator(cfg, 1, conditions="evaluate")
    outcomes = final.outcomes(best[None])
    ok = [bool(o["success"]) for o in outcomes]
    summary.update(success_rate=float(np.mean(ok)), success_ci=list(wilson(sum(ok), len(ok))),
                   evaluation_conditions=outcomes,
                   wall_s=round(wall, 2),
                   dog_steps_per_s=round(evaluator.steps_done / max(time.perf_counter() - t0, 1e-9)))
    return finish_run(out, summary)


def early_check_due(cfg: EvolveConfig, generation: int) -> bool:
    """Whether an early stop's check runs before ``generation`` (every ``stop_every`` generations
    done, and not before the last: the end's selection is the same)."""
    return bool(cfg.stop_success) and 0 < generation < cfg.generations and generation % cfg.stop_every == 0


def check_early_stop(cfg: EvolveConfig, cand, opt, out: str):
    """Select on validation now; (genome, report) if the chosen one meets ``cfg.stop_success`` on
    the selection's starts and again on as many other validation starts, drawn for this check
    (``confirmed``: the best of several candidates on one draw overstates its rate, a draw it was
    not chosen on does not), else None. Each check is a line of ``out``/checks.jsonl (a resume's
    repeat of a check repeats its line)."""
    best, report = select_on_validation(cfg, cand, opt.best)
    cfg = selection_config(cfg)
    line = {"generation": opt.generation, "chosen": report["chosen"], "success_rate": report["success_rate"]}
    if report["success_rate"] >= cfg.stop_success:
        conds = draw(run_task(cfg), cfg.validation_starts, cfg.seed, "validation", opt.generation)
        ok = [o["success"] for o in build_evaluator(cfg, 1, conditions=conds).outcomes(best[None])]
        line["confirmed"] = report["confirmed"] = float(np.mean(ok))
    line["stop"] = "confirmed" in line and line["confirmed"] >= cfg.stop_success
    with open(os.path.join(out, "checks.jsonl"), "a", encoding="utf-8") as f:
        f.write(json.dumps(line) + "\n")
    return (best, report) if line["stop"] else None


class Candidates:
    """The best genome of each of the last ``keep`` generations, and the optimiser's centre after
    each where it has one (Optimizer.center), kept in ``path`` (atomically, after every generation;
    on resume cut back to the generations the checkpoint holds)."""

    def __init__(self, path: str, keep: int, done: int):
        self.path, self.keep = path, int(keep)
        self.rows = []  # (generation, fitness (nan for a centre), genome, label)
        if done and os.path.exists(path):
            with np.load(path) as z:
                kind = z["kind"] if "kind" in z.files else np.zeros(len(z["generation"]), int)
                self.rows = [(int(g), float(v), x, _label(int(g), int(c)))
                             for g, v, x, c in zip(z["generation"], z["fitness"], z["genome"], kind) if g <= done]

    def add(self, generation: int, X, f, center=None) -> None:
        f = np.where(np.isfinite(f), f, np.inf)
        k = int(np.argmin(f))
        new = [(int(generation), float(f[k]), np.asarray(X[k], float), _label(generation, 0))]
        if center is not None:
            new.append((int(generation), float("nan"), np.asarray(center, float), _label(generation, 1)))
        self.rows = [r for r in self.rows + new if r[0] > generation - self.keep]
        atomic_savez(self.path, generation=np.array([r[0] for r in self.rows]),
                     fitness=np.array([r[1] for r in self.rows]), genome=np.array([r[2] for r in self.rows]),
                     kind=np.array([int(r[3].startswith("centre")) for r in self.rows]))

    def with_best(self, best_seen) -> tuple:
        """(genomes, labels): the best seen, then every kept row, for selection on validation."""
        return [best_seen[0]] + [r[2] for r in self.rows], ["best seen"] + [r[3] for r in self.rows]


def _label(generation: int, kind: int) -> str:
    return f"{'centre after' if kind else 'generation'} {generation}"


def selection_config(cfg: EvolveConfig) -> EvolveConfig:
    """``cfg`` as selection on validation runs it: on ``select_episode_s`` episodes where set."""
    return cfg if cfg.select_episode_s is None else replace(cfg, episode_s=cfg.select_episode_s)


def select_on_validation(cfg: EvolveConfig, cand: Candidates, best_seen) -> tuple:
    """(genome, report): of the kept generation bests and the best seen, the one that succeeds on
    most of ``cfg.validation_starts`` starts of the validation stream (then the lowest mean fitness
    there); never the starts results are reported on."""
    genomes, labels = cand.with_best(best_seen)
    cfg = selection_config(cfg)
    conds = draw(run_task(cfg), cfg.validation_starts, cfg.seed, "validation")
    ev = build_evaluator(cfg, len(genomes), conditions=conds)
    return choose(genomes, labels, ev.outcomes(np.array(genomes)), len(conds))


def choose(genomes, labels, outcomes, n_starts: int) -> tuple:
    """(genome, report): of ``genomes``, whose ``outcomes`` are genome-major over ``n_starts``
    starts, the one that succeeds most often, then with the lowest mean fitness."""
    ok = np.array([o["success"] for o in outcomes], float).reshape(len(genomes), n_starts)
    fit = np.array([o["fitness"] for o in outcomes], float).reshape(len(genomes), n_starts).mean(axis=1)
    fit = np.where(np.isfinite(fit), fit, np.inf)
    k = int(np.lexsort((fit, -ok.mean(axis=1)))[0])
    return np.asarray(genomes[k]), {"starts": n_starts, "chosen": labels[k], "success_rate": float(ok[k].mean()),
                                    "fitness": float(fit[k]),
                                    "candidates": [{"what": w, "success_rate": float(r), "fitness": float(v)}
                                                   for w, r, v in zip(labels, ok.mean(axis=1), fit)]}
