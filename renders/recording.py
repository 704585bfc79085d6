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
from evolution.kernels import A_FIT, KIND_F1, KIND_F2, KIND_F3, kernel_accumulate

KINDS = {"F1": KIND_F1, "F2": KIND_F2, "F3": KIND_F3}


def record(task, spec, genome, condition) -> dict:
    """Run one genome on one condition and keep every control period of it."""
    ev = Evaluator(task, 1, spec, conditions=(condition,))
    w = ev.worlds
    w.set_genomes(np.asarray(genome)[None])
    w.reset(ev.posture, yaw_deg=ev.yaw, height=0.0 if ev.water is not None else None)
    acc = np.zeros((1, ev.acc.shape[1]))
    acc[:, 3] = -1
    acc[:, 5] = 1e9
    ev.acc.from_numpy(acc.astype(ev._np))
    d = w.sim.device_arrays()
    keys = ("t", "body_pos", "body_quat", "qpos", "cpg", "sensors", "light_pos", "fitness")
    out = {k: [] for k in keys}
    for _ in range(ev.n_control):
        t = w.time
        w.control_step()
        kernel_accumulate(KINDS[task.fitness], t, 0.0 if ev.water is None else ev.water.level, ev.head, 1.0,
                          w._a["dmap"], w._a["sens"], d["xpos"], w._a["lightpos"], ev.acc)
        out["t"].append(w.time)
        out["body_pos"].append(w.sim.body_pos()[0])
        out["body_quat"].append(w.sim.body_quat()[0])
        out["qpos"].append(w.sim.qpos()[0])
        out["cpg"].append(w.cpg_state()[0])
        out["sensors"].append(w.sensors()[0])
        out["light_pos"].append(w.light_positions()[0])
        out["fitness"].append(ev.acc.to_numpy()[0, A_FIT])
    rec = {k: np.asarray(v, float) for k, v in out.items()}
    rec["task"] = task.name
    rec["water_level"] = None if ev.water is None else ev.water.level
    rec["model"] = w.model
    return rec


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
