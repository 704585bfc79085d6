"""An OpenAI-style evolution strategy (Salimans, Ho, Chen, Sidor and Sutskever 2017): a Gaussian
search distribution of fixed spread ``sigma`` around a mean theta, sampled in antithetic pairs
theta +- sigma eps, the values replaced by centred ranks in [-0.5, 0.5] (fitness shaping, so that
one lucky draw weighs no more than any other first place), and the mean moved by Adam along the
estimated gradient

    g = 1 / (n sigma) * sum_i rank_i eps_i        (minimising: theta descends g)

with an L2 weight decay on theta. The paper's defaults for its robots: sigma 0.02, Adam's step
0.01; here the step defaults to half of ``sigma``, so that ``sigma0`` sets both as in the other
optimisers. The mean is the distribution's centre (``center``), a candidate for selection.
"""

from __future__ import annotations

import numpy as np

from .base import Optimizer


def centred_ranks(f: np.ndarray) -> np.ndarray:
    """(n,) ranks of ``f`` mapped linearly onto [-0.5, 0.5] (the lowest value -0.5); ties broken by
    position, which keeps the result deterministic."""
    n = len(f)
    r = np.empty(n)
    r[np.argsort(f, kind="stable")] = np.arange(n)
    return r / max(n - 1, 1) - 0.5


class OpenAIES(Optimizer):
    name = "openai-es"

    def __init__(self, dim: int, *, seed: int = 0, bounds=(-1.0, 1.0), pop_size: int | None = None, x0=None,
                 sigma0: float | None = None, lr: float | None = None, weight_decay: float = 0.005,
                 beta1: float = 0.9, beta2: float = 0.999):
        super().__init__(dim, seed=seed, bounds=bounds)
        n = int(pop_size or 64)
        if n < 2:
            raise ValueError(f"pop_size must be at least 2 (antithetic pairs), got {n}")
        self.pop_size = n + n % 2  # pairs
        self.sigma = float(sigma0 if sigma0 is not None else 0.02 * float(np.mean(self.hi - self.lo)))
        self.lr = float(lr if lr is not None else 0.5 * self.sigma)
        self.weight_decay, self.beta1, self.beta2 = float(weight_decay), float(beta1), float(beta2)
        self.theta = (self.lo + self.hi) / 2 if x0 is None else np.clip(np.asarray(x0, float), self.lo, self.hi)
        self.m = np.zeros(dim)
        self.v = np.zeros(dim)
        self.t = 0
        self.eps = None

    def _ask(self):
        half = self.rng.standard_normal((self.pop_size // 2, self.dim))
        self.eps = np.concatenate([half, -half])
        return self.theta + self.sigma * self.eps

    def _tell(self, X, f):
        # clipping at the bounds in ask() moves some samples: the gradient uses what was evaluated
        eps = (X - self.theta) / self.sigma
        g = centred_ranks(f) @ eps / (len(f) * self.sigma) + self.weight_decay * self.theta
        self.t += 1
        self.m = self.beta1 * self.m + (1 - self.beta1) * g
        self.v = self.beta2 * self.v + (1 - self.beta2) * g * g
        mhat = self.m / (1 - self.beta1 ** self.t)
        vhat = self.v / (1 - self.beta2 ** self.t)
        self.theta = np.clip(self.theta - self.lr * mhat / (np.sqrt(vhat) + 1e-8), self.lo, self.hi)

    def center(self):
        return self.theta.copy()

    def _arrays(self):
        return {"theta": self.theta, "m": self.m, "v": self.v, "t": self.t, "sigma": self.sigma, "lr": self.lr}

    def _load_arrays(self, d):
        self.theta, self.m, self.v = d["theta"], d["m"], d["v"]
        self.t, self.sigma, self.lr = int(d["t"]), float(d["sigma"]), float(d["lr"])
