"""Rollouts as data: a documented NPZ recording of one world of a DogWorlds run.

Arrays (T frames, one per control period): ``t`` (T,) s; ``body_pos`` (T, nbody, 3) m and
``body_quat`` (T, nbody, 4) wxyz, world frame; ``qpos`` (T, nq) MuJoCo layout; ``cpg`` (T, 8)
x then y of the oscillators LF RF LH RH; ``sensors`` (T, 35) the controller's inputs (dog.controller);
``light_pos`` (T, 3) m; ``fitness`` (T,) the running fitness sum; scalars ``task``, ``water_level``
(nan on land). Users' figure scripts start from ``load_recording``.
"""

from __future__ import annotations

import os

import numpy as np

from evolution.evaluate import Evaluator
from evolution.kernels import A_FIT
from tiphys import hostmem

KEYS = ("t", "body_pos", "body_quat", "qpos", "cpg", "sensors", "light_pos", "fitness")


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


def save_recording(rec: dict, path: str) -> None:
    tmp = f"{path}.tmp{os.getpid()}.npz"
    arrays = {k: v for k, v in rec.items() if isinstance(v, np.ndarray)}
    wl = rec.get("water_level")
    np.savez(tmp, **arrays, task=rec["task"], water_level=np.nan if wl is None else wl)
    os.replace(tmp, path)


def load_recording(path: str, model=None) -> dict:
    with np.load(path) as z:
        rec = {k: z[k] for k in z.files}
    rec["task"] = str(rec["task"])
    wl = float(rec["water_level"])
    rec["water_level"] = None if np.isnan(wl) else wl
    if model is not None:
        rec["model"] = model
    return rec
