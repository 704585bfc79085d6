"""A real-coded genetic algorithm with the literature's crossovers and generation models.

Defaults: AREX crossover with the JGG generation model (Kobayashi 2009; Akimoto et al. 2009, 2010),
the combination that comes closest to CMA-ES on smooth problems and keeps the population's spread
on multimodal ones; REX preserves the mean and covariance of its parents, JGG replaces exactly the
parents it drew by the best of their children, so the population never collapses early.

Generation models: "jgg" (just generation gap), "mgg" (minimal generation gap, Satoh et al. 1996,
the usual partner of UNDX: two parents, their family's best and a rank-roulette pick survive) and
"elitist" ((mu + lambda) with binary tournaments). Crossovers: "arex" (REX with the adaptive
expansion rate of Akimoto et al. 2009: children are centred on the rank-weighted mean of the
parents, and the expansion rate grows while the best children lie far along the parents' spread),
"rex", "spx" (multi-parent), "undx" (three parents), "blx" and "sbx" (two parents). Optional
"gaussian" or "polynomial" mutation; bounds by reflection or clipping.
"""

from __future__ import annotations

import numpy as np

from . import operators as op
from .base import Optimizer

CROSSOVERS = ("arex", "rex", "spx", "undx", "blx", "sbx")
GENERATIONS = ("jgg", "mgg", "elitist")
MUTATIONS = ("none", "gaussian", "polynomial")


class RCGA(Optimizer):
    name = "rcga"

    def __init__(self, dim: int, *, seed: int = 0, bounds=(-1.0, 1.0), pop_size: int | None = None,
                 crossover: str = "arex", generation: str = "jgg", n_parents: int | None = None,
                 n_children: int | None = None, mutation: str = "none", mutation_rate: float | None = None,
                 sigma: float = 0.1, x0=None, sigma0: float | None = None, bound_mode: str = "reflect"):
        super().__init__(dim, seed=seed, bounds=bounds)
        for v, allowed, what in ((crossover, CROSSOVERS, "crossover"), (generation, GENERATIONS, "generation"),
                                 (mutation, MUTATIONS, "mutation"), (bound_mode, ("reflect", "clip"), "bound_mode")):
            if v not in allowed:
                raise ValueError(f"RCGA: unknown {what} {v!r}; choose one of {', '.join(allowed)}")
        self.crossover, self.gen_model, self.mutation, self.bound_mode = crossover, generation, mutation, bound_mode
        self.pop_size = int(pop_size or min(max(14 * dim, 32), 512))  # JGG's usual 14 n, capped
        if generation == "jgg":
            k = n_parents or min(dim + 1, self.pop_size // 2)
        elif generation == "mgg":
            k = 3 if crossover == "undx" else (n_parents or 2)
        else:
            k = self.pop_size
        if crossover == "undx":
            k = max(k, 3)
        self.n_parents = int(k)
        default_children = {"jgg": max(min(4 * dim, self.pop_size), self.n_parents), "mgg": 2 * max(10, dim),
                            "elitist": self.pop_size}[generation]
        self.n_children = int(n_children or default_children)
        if self.pop_size < self.n_parents or (generation == "jgg" and self.n_children < self.n_parents):
            raise ValueError("RCGA: pop_size >= n_parents and n_children >= n_parents are needed")
        self.mutation_rate = 1.0 / dim if mutation_rate is None else float(mutation_rate)
        self.sigma = float(sigma)
        self.x0 = None if x0 is None else np.broadcast_to(np.asarray(x0, float), (dim,)).copy()
        self.sigma0 = sigma0
        self.pop_x = None
        self.pop_f = None
        self.parents = np.zeros(0, int)
        if crossover == "arex" and generation != "jgg":
            raise ValueError("RCGA: arex adapts its expansion rate from JGG's selection; use generation='jgg'")
        self.alpha = 1.0  # AREX expansion rate
        self.alpha_lr = 1.0 / (5.0 * dim)  # its learning rate
        self.eps = np.zeros((0, 0))

    # ---- ask ------------------------------------------------------------------------------
    def _initial(self):
        if self.x0 is not None:
            s = self.sigma0 if self.sigma0 is not None else 0.1 * (self.hi - self.lo)
            X = self.x0 + s * self.rng.normal(size=(self.pop_size, self.dim))
        else:
            X = self.rng.uniform(self.lo, self.hi, (self.pop_size, self.dim))
        return op.handle_bounds(X, self.lo, self.hi, self.bound_mode)

    def _arex_children(self, P, fP, n):
        """AREX: around the rank-weighted mean of the parents (best first), expansion alpha; the
        normal coefficients eps are kept to adapt alpha once the children are ranked."""
        mu = len(P)
        P = P[np.argsort(fP, kind="stable")]
        w = 2.0 * (mu - np.arange(mu)) / (mu * (mu + 1.0))
        centre = w @ P
        self.eps = self.rng.normal(0, 1.0 / np.sqrt(mu - 1), (n, mu))
        C = centre + self.alpha * self.eps @ (P - P.mean(axis=0))
        return op.handle_bounds(C, self.lo, self.hi, self.bound_mode)

    def _adapt_alpha(self, f):
        """alpha <- max(1, alpha sqrt((1 - c) + c L_cdp / L_avg)) from the mu best children's eps."""
        mu = self.eps.shape[1]
        e = self.eps[np.argsort(f, kind="stable")[:mu]].mean(axis=0)
        l_cdp = self.alpha ** 2 * (mu - 1) * (np.sum(e * e) - e.sum() ** 2 / mu)
        l_avg = self.alpha ** 2 * (mu - 1) / mu
        self.alpha = max(1.0, self.alpha * np.sqrt((1 - self.alpha_lr) + self.alpha_lr * l_cdp / l_avg))

    def _children(self, P, n):
        r = self.rng
        if self.crossover == "rex":
            C = op.rex(r, P, n)
        elif self.crossover == "spx":
            C = op.spx(r, P, n)
        else:
            C = np.empty((n, self.dim))
            for c in range(n):
                i = r.choice(len(P), 3 if self.crossover == "undx" else 2, replace=False)
                if self.crossover == "undx":
                    C[c] = op.undx(r, P[i[0]], P[i[1]], P[i[2]], 1)[0]
                elif self.crossover == "blx":
                    C[c] = op.blx_alpha(r, P[i[0]], P[i[1]], 1)[0]
                else:
                    C[c] = op.sbx(r, P[i[0]], P[i[1]], 1)[0]
        if self.mutation == "gaussian":
            C = op.gaussian_mutation(r, C, self.mutation_rate, self.sigma, self.hi - self.lo)
        elif self.mutation == "polynomial":
            C = op.polynomial_mutation(r, C, self.mutation_rate, self.lo, self.hi)
        return op.handle_bounds(C, self.lo, self.hi, self.bound_mode)

    def _ask(self):
        if self.pop_f is None:
            return self._initial()
        if self.gen_model == "elitist":
            # parents drawn by binary tournaments, in pairs (or triples for UNDX)
            k = 2 if self.crossover in ("blx", "sbx") else 3
            C = np.empty((self.n_children, self.dim))
            for c in range(self.n_children):
                C[c] = self._children(self.pop_x[op.tournament(self.rng, self.pop_f, k)], 1)[0]
            return C
        self.parents = self.rng.choice(self.pop_size, self.n_parents, replace=False)
        if self.crossover == "arex":
            return self._arex_children(self.pop_x[self.parents], self.pop_f[self.parents], self.n_children)
        return self._children(self.pop_x[self.parents], self.n_children)

    # ---- tell -----------------------------------------------------------------------------
    def _tell(self, X, f):
        if self.pop_f is None:
            self.pop_x, self.pop_f = X.copy(), f.copy()
            return
        if self.gen_model == "jgg":
            if self.crossover == "arex":
                self._adapt_alpha(f)
            best = np.argsort(f, kind="stable")[: self.n_parents]
            self.pop_x[self.parents], self.pop_f[self.parents] = X[best], f[best]
        elif self.gen_model == "mgg":
            pair = self.parents[:2]
            fam_x = np.concatenate([self.pop_x[pair], X])
            fam_f = np.concatenate([self.pop_f[pair], f])
            order = np.argsort(fam_f, kind="stable")
            rest = order[1:]
            w = 1.0 / np.arange(1, len(rest) + 1)  # rank roulette
            second = rest[self.rng.choice(len(rest), p=w / w.sum())]
            keep = [order[0], second]
            self.pop_x[pair], self.pop_f[pair] = fam_x[keep], fam_f[keep]
        else:
            allx = np.concatenate([self.pop_x, X])
            allf = np.concatenate([self.pop_f, f])
            keep = np.argsort(allf, kind="stable")[: self.pop_size]
            self.pop_x, self.pop_f = allx[keep], allf[keep]

    # ---- state ----------------------------------------------------------------------------
    def _arrays(self):
        d = {"parents": self.parents, "alpha": np.asarray(self.alpha), "eps": self.eps}
        if self.pop_f is not None:
            d.update(pop_x=self.pop_x, pop_f=self.pop_f)
        return d

    def _load_arrays(self, d):
        self.parents = d["parents"].astype(int)
        self.alpha = float(d["alpha"])
        self.eps = d["eps"]
        self.pop_x = d.get("pop_x")
        self.pop_f = d.get("pop_f")
