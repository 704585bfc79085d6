"""Evolving the arbitration itself (beyond the report): a small network that chooses, every
control period, which evolved behaviour drives the dog, from the same sensed quantities the
hand-written rules test (composition.kernels.kernel_arbitrate_net).

The behaviours stay frozen; only the arbiter's weights evolve, with the RCGA, on the composition's
``[[train]]`` conditions, against the composition's own fitness (F2 on land, F3 in water). Success is
then measured on the composition's evaluation ``[[condition]]``s, as for the hand-written rules.

DIR/log.jsonl, DIR/checkpoint.npz (atomic, for --resume), DIR/best.npz (the arbiter), and at the
end DIR/summary.json (success on the evaluation conditions, the behaviours each used).
"""

from __future__ import annotations

import os
from dataclasses import replace

import numpy as np

from ..run import finish_run
from .arbiter_net import ArbiterSpec, save_arbiter
from .compose import Composer, CompositionError
from .tune import evolve_candidates


def evolve_arbiter(comp, out: str, population: int = 16, generations: int = 10, seed: int = 0,
                   sigma0: float = 0.5, resume: bool = False, progress=None) -> dict:
    """Evolve an arbiter for ``comp`` (a compose.Composition with [[train]] conditions) into ``out``."""
    from evolution.optim import make_optimizer


    if not comp.train:
        raise CompositionError(f"composition {comp.name}: evolving an arbiter needs [[train]] conditions")
    if len(comp.behaviours) < 2:
        raise CompositionError(f"composition {comp.name}: one behaviour, nothing for an arbiter to choose")
    comp = replace(comp, arbiter="")
    spec = ArbiterSpec(len(comp.behaviours))
    opt = make_optimizer("rcga", spec.genome_length, seed=seed, bounds=(-3.0, 3.0), pop_size=population,
                         x0=np.zeros(spec.genome_length), sigma0=sigma0)
    batch = max(len(opt.ask()), getattr(opt, "n_children", 0), population)
    composer = Composer(comp, comp.train, candidates=batch, evolving="arbiter")
    best = os.path.join(out, "best.npz")
    wall, _ = evolve_candidates(opt, composer, out, generations, resume,
                                lambda g, v: save_arbiter(best, spec, g, v, composition=comp.name), progress)
    final = Composer(replace(comp, arbiter=best))
    outcomes = final.run()
    summary = {"composition": comp.name, "generations": opt.generation, "evaluations": opt.evaluations,
               "best_fitness": opt.best[1], "success_rate": float(np.mean([o["success"] for o in outcomes])),
               "evaluation_conditions": outcomes, "wall_s": round(wall, 2)}
    return finish_run(out, summary)
