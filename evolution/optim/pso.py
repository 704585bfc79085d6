"""Particle swarm optimisation (the report names it as an alternative): global best, constriction
coefficients of Clerc and Kennedy (w = 0.7298, c1 = c2 = 1.4962), velocities clamped to half the range.
The swarm starts uniform over the bounds, or with ``x0`` as a Gaussian cloud of spread ``sigma0``
around it (its velocities of the same spread), to continue a genome as the other optimisers do."""

from __future__ import annotations

import numpy as np

from .base import Optimizer


class PSO(Optimizer):
    name = "pso"

    def __init__(self, dim: int, *, seed: int = 0, bounds=(-1.0, 1.0), pop_size: int | None = None,
                 w: float = 0.7298, c1: float = 1.4962, c2: float = 1.4962, x0=None, sigma0: float = 0.1):
        super().__init__(dim, seed=seed, bounds=bounds)
        self.pop_size = int(pop_size or min(max(4 * dim, 20), 256))
        self.w, self.c1, self.c2 = w, c1, c2
        span = self.hi - self.lo
        if x0 is None:
            self.x = self.rng.uniform(self.lo, self.hi, (self.pop_size, dim))
            self.v = self.rng.uniform(-0.25 * span, 0.25 * span, (self.pop_size, dim))
        else:
            self.x = np.clip(np.asarray(x0, float) + sigma0 * self.rng.standard_normal((self.pop_size, dim)),
                             self.lo, self.hi)
            self.v = sigma0 * self.rng.standard_normal((self.pop_size, dim))
        self.pbest_x = self.x.copy()
        self.pbest_f = np.full(self.pop_size, np.inf)

    def _ask(self):
        return self.x

    def _tell(self, X, f):
        better = f < self.pbest_f
        self.pbest_x[better], self.pbest_f[better] = X[better], f[better]
        g = self.pbest_x[np.argmin(self.pbest_f)]
        r1, r2 = self.rng.random(X.shape), self.rng.random(X.shape)
        vmax = 0.5 * (self.hi - self.lo)
        self.v = np.clip(self.w * self.v + self.c1 * r1 * (self.pbest_x - X) + self.c2 * r2 * (g - X), -vmax, vmax)
        x = X + self.v
        out = (x < self.lo) | (x > self.hi)
        self.v[out] *= -0.5
        self.x = np.clip(x, self.lo, self.hi)

    def _arrays(self):
        return {"x": self.x, "v": self.v, "pbest_x": self.pbest_x, "pbest_f": self.pbest_f}

    def _load_arrays(self, d):
        self.x, self.v, self.pbest_x, self.pbest_f = d["x"], d["v"], d["pbest_x"], d["pbest_f"]
