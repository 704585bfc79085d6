"""CMA-ES (Hansen) through the ``cma`` package, behind the same ask/tell interface: the reference
the RCGA benchmark compares against. ``pip install cma``."""

from __future__ import annotations

import pickle

import numpy as np

from .base import Optimizer


class CMA(Optimizer):
    name = "cma"

    def __init__(self, dim: int, *, seed: int = 0, bounds=(-1.0, 1.0), pop_size: int | None = None, x0=None,
                 sigma0: float | None = None, diagonal: bool = False):
        super().__init__(dim, seed=seed, bounds=bounds)
        try:
            import cma
        except ImportError:
            raise ImportError("the CMA-ES baseline needs the 'cma' package: pip install cma") from None
        x0 = (self.lo + self.hi) / 2 if x0 is None else np.asarray(x0, float)
        s0 = sigma0 if sigma0 is not None else 0.3 * float(np.mean(self.hi - self.lo))
        opts = {"seed": seed + 1, "bounds": [list(self.lo), list(self.hi)], "verbose": -9}
        if pop_size:
            opts["popsize"] = int(pop_size)
        if diagonal:  # separable CMA-ES: O(n) per sample, for genomes of hundreds of genes
            opts["CMA_diagonal"] = True
        self.es = cma.CMAEvolutionStrategy(list(x0), s0, opts)
        self.pop_size = self.es.popsize

    def _ask(self):
        return np.array(self.es.ask())

    def _tell(self, X, f):
        self.es.tell(list(X), list(np.where(np.isfinite(f), f, 1e300)))

    def center(self):
        return np.clip(np.asarray(self.es.mean, float), self.lo, self.hi)

    def _arrays(self):
        return {"es": np.frombuffer(pickle.dumps(self.es), dtype=np.uint8)}

    def _load_arrays(self, d):
        self.es = pickle.loads(d["es"].tobytes())
