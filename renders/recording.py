"""Rollouts as data: a documented NPZ recording of one world of a DogWorlds run.

Arrays (T frames, one per control period): ``t`` (T,) s; ``body_pos`` (T, nbody, 3) m and
``body_quat`` (T, nbody, 4) wxyz, world frame; ``qpos`` (T, nq) MuJoCo layout; ``cpg`` (T, 8)
x then y of the oscillators LF RF LH RH; ``sensors`` (T, 35) the controller's inputs (dog.controller);
``light_pos`` (T, 3) m; ``fitness`` (T,) the running fitness sum; scalars ``task``, ``water_level``
(nan on land). Users' figure scripts start from ``load_recording``; ``evolution.replay`` makes
recordings from an evaluation.
"""

from __future__ import annotations

import os

import numpy as np

KEYS = ("t", "body_pos", "body_quat", "qpos", "cpg", "sensors", "light_pos", "fitness")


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
