"""Operators of the real-coded GA literature, as small pure functions of (rng, parents, ...).

Parents are rows of an array; every function returns children as rows.
"""

from __future__ import annotations

import numpy as np


def blx_alpha(rng, p1, p2, n: int, alpha: float = 0.5):
    """BLX-alpha (Eshelman and Schaffer 1993): uniform in the parents' box widened by alpha each side."""
    lo, hi = np.minimum(p1, p2), np.maximum(p1, p2)
    d = hi - lo
    return rng.uniform(lo - alpha * d, hi + alpha * d, size=(n, len(p1)))


def sbx(rng, p1, p2, n: int, eta: float = 15.0):
    """Simulated binary crossover (Deb and Agrawal 1995), distribution index eta."""
    u = rng.random((n, len(p1)))
    beta = np.where(u <= 0.5, (2 * u) ** (1 / (eta + 1)), (1 / (2 * (1 - u))) ** (1 / (eta + 1)))
    sign = np.where(rng.random((n, 1)) < 0.5, 1.0, -1.0)
    return 0.5 * ((p1 + p2) + sign * beta * (p1 - p2))


def undx(rng, p1, p2, p3, n: int, sigma_xi: float = 0.5, sigma_eta: float | None = None):
    """Unimodal normal distribution crossover (Ono and Kobayashi 1997): along the p1-p2 axis with
    sd sigma_xi |d|, orthogonally with sd sigma_eta D, D the distance of p3 from that axis."""
    dim = len(p1)
    sigma_eta = 0.35 / np.sqrt(dim) if sigma_eta is None else sigma_eta
    m = 0.5 * (p1 + p2)
    d = p2 - p1
    nd = np.linalg.norm(d)
    e = d / nd if nd > 0 else np.zeros(dim)
    v = p3 - p1
    D = np.linalg.norm(v - (v @ e) * e)
    xi = rng.normal(0, sigma_xi, (n, 1))
    eta = rng.normal(0, sigma_eta * D, (n, dim))
    eta -= (eta @ e)[:, None] * e  # the orthogonal complement of the axis
    return m + xi * d + eta


def rex(rng, parents, n: int, expansion: float = 1.0):
    """Real-coded ensemble crossover REX (Kobayashi 2009), normal variant: g + sum xi_i (x_i - g),
    xi_i ~ N(0, expansion^2 / (k - 1)) for k parents; it keeps the parents' mean and covariance."""
    k = len(parents)
    g = parents.mean(axis=0)
    xi = rng.normal(0, expansion / np.sqrt(max(k - 1, 1)), (n, k))
    return g + xi @ (parents - g)


def spx(rng, parents, n: int, epsilon: float | None = None):
    """Simplex crossover SPX (Tsutsui et al. 1999): uniform in the parents' simplex expanded by epsilon
    (default sqrt(k + 1) for k parents) about its centre."""
    k = len(parents)
    eps = np.sqrt(k + 1) if epsilon is None else epsilon
    g = parents.mean(axis=0)
    y = g + eps * (parents - g)
    out = np.empty((n, parents.shape[1]))
    for c in range(n):
        r = rng.random(k - 1) ** (1.0 / np.arange(1, k))
        cc = np.zeros(parents.shape[1])
        for j in range(1, k):
            cc = r[j - 1] * (y[j - 1] - y[j] + cc)
        out[c] = y[k - 1] + cc
    return out


def gaussian_mutation(rng, X, rate: float, sigma: float, span):
    """Each gene with probability rate: += N(0, (sigma span)^2)."""
    mask = rng.random(X.shape) < rate
    return X + mask * rng.normal(0, 1, X.shape) * sigma * span


def polynomial_mutation(rng, X, rate: float, lo, hi, eta: float = 20.0):
    """Polynomial mutation (Deb and Goyal 1996) with distribution index eta."""
    u = rng.random(X.shape)
    d = np.where(u < 0.5, (2 * u) ** (1 / (eta + 1)) - 1, 1 - (2 * (1 - u)) ** (1 / (eta + 1)))
    mask = rng.random(X.shape) < rate
    return X + mask * d * (hi - lo)


def handle_bounds(X, lo, hi, mode: str = "reflect"):
    """Bring candidates back inside [lo, hi]: "clip", or "reflect" (mirror at the violated bound)."""
    if mode == "clip":
        return np.clip(X, lo, hi)
    span = hi - lo
    Y = np.mod(X - lo, 2 * span)
    Y = np.where(Y > span, 2 * span - Y, Y)
    return lo + Y


def tournament(rng, f, n: int, size: int = 2):
    """Indices of n tournament winners (smallest value) among random groups of ``size``."""
    idx = rng.integers(0, len(f), (n, size))
    return idx[np.arange(n), np.argmin(f[idx], axis=1)]
