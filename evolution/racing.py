"""Racing a generation over its training starts: fewer starts for the clearly worse genomes.

With ``race_starts = k`` (EvolveConfig) a generation's ``train_starts = n`` drawn starts (the same
draw as without racing) are run in two rounds: every genome runs the first k; the best
``race_keep`` share of them by that mean (ties by their place in the generation) run the other
n - k. A survivor's fitness is its mean over all n starts, exactly what the plain evaluation gives
it (a world never depends on the others); an eliminated genome's is its mean over the k, moved behind
the worst survivor, so that every rank-based optimiser sees the survivors first, in the order of
their full means, then the eliminated in the order of theirs. A diverged world still makes its
genome's fitness NaN. The cost is k + race_keep (n - k) starts a genome instead of n.
"""

from __future__ import annotations

import math

import numpy as np

from .starts import draw


class RacingEvaluator:
    """Drop-in for Evaluator.evaluate on drawn training starts (``evaluate.build_evaluator`` makes
    one when ``cfg.race_starts`` is set): ``first`` runs every genome on the first starts, ``rest``
    the survivors on the others; both are allocated once, at full size."""

    def __init__(self, task, cfg, n_individuals: int, make):
        """``make(n_individuals, conditions)``: an Evaluator of the run's task and shaping."""
        self.task, self.seed = task, cfg.seed
        self.n, self.k, self.keep = cfg.train_starts, cfg.race_starts, cfg.race_keep
        conds = draw(task, self.n, self.seed, "train", generation=0)
        self.first = make(n_individuals, conds[: self.k])
        self.n_survivors = survivors(n_individuals, self.keep)
        self.rest = make(self.n_survivors, conds[self.k:])

    @property
    def steps_done(self) -> int:
        return self.first.steps_done + self.rest.steps_done

    def evaluate(self, genomes, generation: int | None = None) -> np.ndarray:
        """genomes (n, G) -> (n,) fitness (minimisation form), survivors first in rank; see the module."""
        X = np.asarray(genomes, float)
        conds = draw(self.task, self.n, self.seed, "train", 0 if generation is None else generation)
        self.first.set_conditions(conds[: self.k])
        self.rest.set_conditions(conds[self.k:])
        f_first = self.first.evaluate(X)
        s = survivors(len(X), self.keep)
        order = np.argsort(np.where(np.isfinite(f_first), f_first, np.inf), kind="stable")
        kept, out = order[:s], order[s:]
        kept = kept[np.isfinite(f_first[kept])]  # a diverged genome runs no further
        f = f_first.copy()
        if len(kept):
            f_rest = self.rest.evaluate(X[kept])
            f[kept] = (self.k * f_first[kept] + (self.n - self.k) * f_rest) / self.n
        return behind(f, kept, out)


def survivors(n: int, keep: float) -> int:
    """How many of ``n`` genomes run every start: at least one, at most n."""
    return min(n, max(1, math.ceil(keep * n)))


def behind(f, kept, out) -> np.ndarray:
    """``f`` with the eliminated (``out``) moved, keeping their order, behind the worst finite
    survivor (``kept``); NaN stays NaN."""
    f = np.asarray(f, float).copy()
    finite_kept = f[kept][np.isfinite(f[kept])]
    finite_out = np.asarray(out)[np.isfinite(f[out])]
    if len(finite_kept) and len(finite_out):
        worst, best_out = finite_kept.max(), f[finite_out].min()
        if best_out <= worst:  # a margin far above the rounding of the sum, far below any fitness step
            f[finite_out] += worst - best_out + 1e-9 * max(1.0, abs(worst), abs(best_out))
    return f
