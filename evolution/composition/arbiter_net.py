"""The evolved arbiter's network: its size, and its file (an arbiter's best.npz)."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..files import atomic_savez
from .kernels import ARB_IN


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
    atomic_savez(path, arbiter=np.asarray(genome, float), n_behaviours=spec.n_behaviours, hidden=spec.hidden,
                 value=value, composition=composition)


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
