"""Recording rollouts: every control period of the worlds of an evaluation, as the documented
recordings of ``renders.recording`` (the format; this module runs the evaluator that fills it).
"""

from __future__ import annotations

import numpy as np

from renders.recording import KEYS
from tiphys.runtime import hostmem

from .evaluate import Evaluator
from .kernels import A_FIT


def record(task, spec, genome, condition) -> dict:
    """Run one genome on one condition (as the evaluator does) and keep every control period of it."""
    return record_worlds(task, spec, np.asarray(genome)[None], (condition,))[0]


def record_worlds(task, spec, genomes, conditions) -> list:
    """Run genomes (n, G) on conditions (as the evaluator does: every genome on every condition, all
    in one batch) and return one recording per episode, genome-major: index p * len(conditions) + c."""
    G = np.asarray(genomes, float)
    ev = Evaluator(task, len(G), spec, conditions=tuple(conditions))
    frames, keep = collect_worlds(ev, len(G) * ev.n_cond)
    ev.run(G, on_step=keep)
    return frames()


def collect_worlds(ev, n_worlds=None):
    """(frames, keep): pass ``keep`` as an Evaluator.run on_step callback; ``frames()`` then returns one
    recording per world (the first ``n_worlds``, default all)."""
    W = ev.worlds.n_worlds if n_worlds is None else int(n_worlds)
    out = {k: [] for k in KEYS}

    def keep(e):
        w = e.worlds
        out["t"].append(np.full(W, w.time))
        out["body_pos"].append(w.sim.body_pos()[:W])
        out["body_quat"].append(w.sim.body_quat()[:W])
        out["qpos"].append(w.sim.qpos()[:W])
        out["cpg"].append(w.cpg_state()[:W])
        out["sensors"].append(w.sensors()[:W])
        out["light_pos"].append(w.light_positions()[:W])
        out["fitness"].append(hostmem.to_numpy(e.acc)[:W, A_FIT])

    def frames():
        stacked = {k: np.asarray(v, float) for k, v in out.items()}  # (T, W, ...)
        recs = []
        for w in range(W):
            rec = {k: v[:, w] for k, v in stacked.items()}
            rec["task"] = ev.task.name
            rec["water_level"] = None if ev.water is None else ev.water.level
            rec["model"] = ev.worlds.model
            recs.append(rec)
        return recs

    return frames, keep
