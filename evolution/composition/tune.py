"""Tuning a behaviour inside its composition: the behaviour's genome evolves while the
sequence runs, so that it learns to take over from the states the behaviour before it leaves.

A behaviour evolved on its own starts from a calm posture; in a sequence it takes over a dog that
the previous behaviour left moving (walk-to-light, evolved from a still stand, fell over within
0.5 s of taking over from stand-up, which gets the dog up by rocking it). Here the RCGA starts
around the behaviour's own genome (``sigma0``) and evaluates each candidate *in the composition*
on its ``[[train]]`` conditions, with the rules (or arbiter) and the other behaviours frozen,
against the composition's fitness (F2 on land, F3 in water). Success is measured on the
composition's evaluation ``[[condition]]``s.

DIR/log.jsonl, DIR/checkpoint.npz (atomic, for --resume), DIR/best.npz (a behaviour file of the
same task: a composition file may name it, ``walk-to-light = "DIR/best.npz"``), and at the end
DIR/summary.json (success on the evaluation conditions, with the tuned behaviour in place).
"""

from __future__ import annotations

import json
import os
import shutil
import time
from dataclasses import replace

import numpy as np

from ..behaviours import load_behaviour
from ..files import atomic_savez, atomic_write_text
from ..run import Candidates, choose, finish_run, open_run, record_generation
from ..starts import draw
from .compose import Composer, CompositionError


def save_behaviour(path, task, spec, genome, value=np.nan) -> None:
    """A behaviour file (evolution.behaviours.load_behaviour reads it), written atomically."""
    atomic_savez(path, genome=np.asarray(genome, float), value=value, task=task.name, hidden=np.asarray(spec.hidden),
                 gait=task.gait, control_dt=task.control_dt, cpg_feedback=task.cpg_feedback, interface=spec.interface)


def evolve_candidates(opt, composer, out: str, generations: int, resume: bool, save, progress=None,
                      redraw=None, keep: int = 0) -> tuple:
    """The ask/tell loop shared by arbiter and behaviour tuning: each generation's candidates are
    scored by ``composer.fitness``, logged and checkpointed; ``save(genome, value)`` writes the best
    so far. ``redraw(generation)``, if given, returns that generation's starts (a fresh draw);
    with ``keep``, the last ``keep`` generations' bests are kept (out/candidates.npz) for selection
    on validation starts. Returns (wall time in seconds, including that of the run being resumed,
    run.Candidates or None)."""
    ck, log_path, elapsed0 = open_run(opt, out, resume)
    candidates = Candidates(os.path.join(out, "candidates.npz"), keep, opt.generation) if keep else None
    t0 = time.perf_counter()
    while opt.generation < generations:
        if redraw is not None:
            composer.set_conditions(redraw(opt.generation))
        X = opt.ask()
        f = composer.fitness(X)
        m = opt.tell(X, f)
        if candidates is not None:
            candidates.add(opt.generation, X, f, opt.center())
        record_generation(opt, m, elapsed0 + time.perf_counter() - t0, ck, log_path)
        save(*opt.best)
        if progress:
            progress(m)
    return elapsed0 + time.perf_counter() - t0, candidates


def select_in_composition(comp, name: str, cand: Candidates, best_seen, n_starts: int, seed: int) -> tuple:
    """(genome, report): of the kept generation bests and the best seen, the one with which the
    composition succeeds on most of ``n_starts`` starts of the validation stream (then the lowest
    mean fitness there); never the starts results are reported on."""
    genomes, labels = cand.with_best(best_seen)
    conds = draw(comp.task(), n_starts, seed, "validation")
    out = Composer(comp, conds, candidates=len(genomes), evolving=name).run(candidates=np.array(genomes))
    return choose(genomes, labels, out, n_starts)


def check_tunable(comp, name: str, population: int = 32, generations: int = 20, drawn: bool = False) -> None:
    """One-line CompositionError unless behaviour ``name`` of ``comp`` can be tuned as asked
    (``drawn``: on drawn starts, which needs no [[train]] conditions)."""

    if not comp.train and not drawn:
        raise CompositionError(f"composition {comp.name}: tuning a behaviour needs [[train]] conditions")
    if name not in dict(comp.behaviours):
        raise CompositionError(f"composition {comp.name}: no behaviour {name!r} to tune (its behaviours: "
                               f"{', '.join(b for b, _ in comp.behaviours)})")
    if population < 4 or generations < 1:
        raise CompositionError(f"composition {comp.name}: tuning needs a population of at least 4 and at least "
                               f"one generation (got {population}, {generations})")


def evolve_behaviour(comp, name: str, out: str, population: int = 32, generations: int = 20, seed: int = 0,
                     sigma0: float = 0.1, bound: float = 3.0, resume: bool = False, progress=None,
                     start: str | None = None, train_starts: int = 0, validation_starts: int = 0,
                     candidates: int = 8, optimizer: str = "rcga") -> dict:
    """Evolve behaviour ``name`` of ``comp`` in place, starting around the genome of ``start``
    (default: the behaviour as the composition names it); results in ``out``. It trains on the
    composition's [[train]] conditions, or with ``train_starts`` on that many starts drawn afresh
    every generation from the composition's distribution (training stream); with
    ``validation_starts`` the best of the last ``candidates`` generations' bests on that many
    validation starts becomes best.npz (DIR/candidates.npz keeps them, for --resume). ``optimizer``:
    "rcga" (AREX/JGG) or "cma" (separable CMA-ES, as the recipes; its means are candidates too)."""
    from evolution.optim import make_optimizer


    check_tunable(comp, name, population, generations, drawn=train_starts > 0)
    sources = dict(comp.behaviours)
    start = sources[name] if start is None else start
    task, spec, x0 = load_behaviour(start)
    opt = make_optimizer(optimizer, spec.genome_length, seed=seed, bounds=(-bound, bound), pop_size=population,
                         x0=np.clip(x0, -bound, bound), sigma0=sigma0,
                         **({"diagonal": True} if optimizer == "cma" else {}))
    batch = max(len(opt.ask()), getattr(opt, "n_children", 0), population)
    redraw = None
    if train_starts:
        def redraw(generation):
            return draw(comp.task(), train_starts, seed, "train", generation)
    composer = Composer(comp, redraw(0) if redraw else comp.train, candidates=batch, evolving=name)
    best = os.path.join(out, "best.npz")
    wall, cand = evolve_candidates(opt, composer, out, generations, resume,
                                   lambda g, v: save_behaviour(best, task, spec, g, v), progress, redraw,
                                   candidates if validation_starts else 0)
    summary = {"composition": comp.name, "behaviour": name, "started_from": start,
               "generations": opt.generation, "evaluations": opt.evaluations, "best_fitness": opt.best[1],
               "train_starts": train_starts}
    if validation_starts:
        genome, summary["validation"] = select_in_composition(comp, name, cand, opt.best, validation_starts, seed)
        save_behaviour(best, task, spec, genome, summary["validation"]["fitness"])
    tuned = replace(comp, behaviours=tuple((b, best if b == name else s) for b, s in comp.behaviours))
    outcomes = Composer(tuned).run()
    summary.update(success_rate=float(np.mean([o["success"] for o in outcomes])),
                   evaluation_conditions=outcomes, wall_s=round(wall, 2))
    return finish_run(out, summary)


def tune_recipe(comp, recipe, out: str, resume: bool = False, progress=None, start: str | None = None,
                **first) -> dict:
    """Tune ``recipe.behaviour`` of ``comp`` by its recipe (compose.TuneRecipe): one stage in
    ``out``; several in ``out/stage-K``, each from the previous stage's best and with its own
    ``stood_bonus`` and ``success_bonus``, the last one's best.npz and summary.json then copied to
    ``out``. ``first`` overrides the first stage's generations, seed or sigma0 (and ``start`` its
    start); a stage's own optimizer, train_starts or validation_starts override the recipe's for it;
    with ``resume``, finished stages are kept and an interrupted one continues from its checkpoint.
    ``progress`` gets every generation's log line, generations counted over all stages."""
    stages = recipe.stages()
    stages = (replace(stages[0], **{k: v for k, v in first.items() if v is not None}),) + stages[1:]
    src, done_gens, summary = start or recipe.start or None, 0, None
    for k, st in enumerate(stages):
        d = out if len(stages) == 1 else os.path.join(out, f"stage-{k + 1}")
        own = {f: getattr(st, f) for f in ("stood_bonus", "success_bonus") if getattr(st, f) is not None}
        c = replace(comp, **own)  # the stage's own shaping, else the file's
        if resume and os.path.exists(os.path.join(d, "summary.json")):
            with open(os.path.join(d, "summary.json")) as f:
                summary = json.load(f)
        else:
            def moved(m, offset=done_gens):
                return progress({**m, "generation": m["generation"] + offset}) if progress else None

            summary = evolve_behaviour(c, recipe.behaviour, d, recipe.population, st.generations, st.seed, st.sigma0,
                                       resume=resume and os.path.exists(os.path.join(d, "checkpoint.npz")),
                                       progress=moved, start=src, candidates=recipe.candidates,
                                       **recipe.stage_options(st))
        src, done_gens = os.path.join(d, "best.npz"), done_gens + st.generations
    if len(stages) > 1:
        tmp = os.path.join(out, f"best.npz.tmp{os.getpid()}")
        shutil.copyfile(src, tmp)
        os.replace(tmp, os.path.join(out, "best.npz"))
        summary = {**summary, "stages": len(stages), "generations_all_stages": done_gens}
        atomic_write_text(os.path.join(out, "summary.json"), json.dumps(summary, indent=1, default=float))
    return summary
