"""A batched feed-forward network: the controller of the creatures (inputs -> tanh hidden layer ->
tanh outputs in [-1, 1]), one genome per world row."""

from __future__ import annotations

import numpy as np


class MLP:
    """``n_in`` inputs, ``hidden`` tanh units, ``n_out`` tanh outputs; the genome is W1 (n_in x
    hidden), b1, W2 (hidden x n_out), b2, flattened in that order."""

    def __init__(self, n_in: int, hidden: int, n_out: int):
        self.n_in, self.hidden, self.n_out = int(n_in), int(hidden), int(n_out)

    @property
    def genome_length(self) -> int:
        return self.n_in * self.hidden + self.hidden + self.hidden * self.n_out + self.n_out

    def unpack(self, genomes: np.ndarray):
        """(n, genome_length) -> W1 (n, in, hidden), b1 (n, hidden), W2 (n, hidden, out), b2 (n, out)."""
        g = np.atleast_2d(np.asarray(genomes, float))
        if g.shape[1] != self.genome_length:
            raise ValueError(f"genome of {g.shape[1]} genes; this network has {self.genome_length}")
        n, i, h, o = len(g), self.n_in, self.hidden, self.n_out
        k = 0
        out = []
        for shape in ((i, h), (h,), (h, o), (o,)):
            size = int(np.prod(shape))
            out.append(g[:, k:k + size].reshape((n,) + shape))
            k += size
        return out

    def __call__(self, params, x: np.ndarray) -> np.ndarray:
        """params from unpack (one row per world), x (n, n_in) -> (n, n_out) in [-1, 1]."""
        W1, b1, W2, b2 = params
        h = np.tanh(np.einsum("ni,nih->nh", x, W1) + b1)
        return np.tanh(np.einsum("nh,nho->no", h, W2) + b2)
