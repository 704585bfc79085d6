"""Evolving the arbitration itself (beyond the report): a small network that chooses, every
control period, which evolved behaviour drives the dog, from the same sensed quantities the
hand-written rules test (compose_kernels.kernel_arbitrate_net).

The behaviours stay frozen; only the arbiter's weights evolve, with the RCGA, on the composition's
``[[train]]`` conditions, against the composition's own fitness (F2 on land, F3 in water). Success is
then measured on the composition's evaluation ``[[condition]]``s, as for the hand-written rules.

DIR/log.jsonl, DIR/checkpoint.npz (atomic, for --resume), DIR/best.npz (the arbiter), and at the
end DIR/summary.json (success on the evaluation conditions, the behaviours each used).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace

import numpy as np

from .compose_kernels import ARB_IN


@dataclass(frozen=True)
class ArbiterSpec:
    """A tanh network: ARB_IN inputs (7 scaled quantities, then the active behaviour one-hot),
    ``hidden`` units, one score per behaviour; the highest score wins."""

    n_behaviours: int
    hidden: int = 6

    @property
    def genome_length(self) -> int:
        return self.hidden * ARB_IN + self.hidden + self.n_behaviours * self.hidden + self.n_behaviours


def save_arbiter(path, spec: ArbiterSpec, genome, value=np.nan, composition: str = "") -> None:
    tmp = f"{path}.tmp{os.getpid()}.npz"
    np.savez(tmp, arbiter=np.asarray(genome, float), n_behaviours=spec.n_behaviours, hidden=spec.hidden,
             value=value, composition=composition)
    os.replace(tmp, path)


def load_arbiter(what: str):
    """(ArbiterSpec, genome) from an arbiter's best.npz or its run directory."""
    path = os.path.join(what, "best.npz") if os.path.isdir(what) else what
    try:
        with np.load(path) as z:
            spec = ArbiterSpec(int(z["n_behaviours"]), int(z["hidden"]))
            g = np.array(z["arbiter"], float)
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such arbiter file") from None
    except (KeyError, ValueError, OSError) as e:
        raise ValueError(f"{path}: not an evolved arbiter ({e})") from None
    if g.shape != (spec.genome_length,):
        raise ValueError(f"{path}: arbiter has {g.shape} weights, its spec needs {spec.genome_length}")
    return spec, g


def evolve_arbiter(comp, out: str, population: int = 16, generations: int = 10, seed: int = 0,
                   sigma0: float = 0.5, resume: bool = False, progress=None) -> dict:
    """Evolve an arbiter for ``comp`` (a compose.Composition with [[train]] conditions) into ``out``."""
    from evolution.optim import make_optimizer

    from .compose import Composer, CompositionError
    from .run import finish_run
    from .tune import evolve_candidates

    if not comp.train:
        raise CompositionError(f"composition {comp.name}: evolving an arbiter needs [[train]] conditions")
    comp = replace(comp, arbiter="")
    spec = ArbiterSpec(len(comp.behaviours))
    opt = make_optimizer("rcga", spec.genome_length, seed=seed, bounds=(-3.0, 3.0), pop_size=population,
                         x0=np.zeros(spec.genome_length), sigma0=sigma0)
    batch = max(len(opt.ask()), getattr(opt, "n_children", 0), population)
    composer = Composer(comp, comp.train, candidates=batch, evolving="arbiter")
    best = os.path.join(out, "best.npz")
    wall = evolve_candidates(opt, composer, out, generations, resume,
                             lambda g, v: save_arbiter(best, spec, g, v, composition=comp.name), progress)
    final = Composer(replace(comp, arbiter=best))
    outcomes = final.run()
    summary = {"composition": comp.name, "generations": opt.generation, "evaluations": opt.evaluations,
               "best_fitness": opt.best[1], "success_rate": float(np.mean([o["success"] for o in outcomes])),
               "evaluation_conditions": outcomes, "wall_s": round(wall, 2)}
    return finish_run(out, summary)
