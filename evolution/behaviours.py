"""Behaviours: a run directory's best.npz or a genome shipped in the package (evolution/behaviours/)."""

from __future__ import annotations

import os

import numpy as np

from dog.controller import ControllerSpec

from .tasks import get_task

SHIPPED = os.path.join(os.path.dirname(__file__), "behaviours")


def shipped_names() -> list:
    return sorted(f[:-4] for f in os.listdir(SHIPPED) if f.endswith(".npz")) if os.path.isdir(SHIPPED) else []


def behaviour_path(what: str) -> str:
    """The best.npz of a run directory, a .npz file, or a shipped behaviour's file."""
    if os.path.isdir(what):
        path = os.path.join(what, "best.npz")
    elif what.endswith(".npz"):
        path = what
    else:
        path = os.path.join(SHIPPED, f"{what}.npz")
    if not os.path.exists(path):
        raise ValueError(f"{what}: neither a run directory with best.npz, a .npz file, nor a shipped behaviour "
                         f"(shipped: {', '.join(shipped_names()) or 'none yet'})")
    return path


def load_behaviour(what: str):
    """(task, ControllerSpec, genome) of a behaviour."""
    path = behaviour_path(what)
    try:
        with np.load(path) as z:
            spec = ControllerSpec(hidden=tuple(int(h) for h in z["hidden"]))
            task, genome = get_task(str(z["task"])), np.asarray(z["genome"], float)
    except (KeyError, OSError, ValueError) as e:
        raise ValueError(f"{path}: not a behaviour file ({e})") from None
    if genome.shape != (spec.genome_length,) or not np.all(np.isfinite(genome)):
        raise ValueError(f"{path}: the genome does not fit its controller (hidden {spec.hidden})")
    return task, spec, genome
