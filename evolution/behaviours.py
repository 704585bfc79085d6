"""Behaviours: a run directory's best.npz or a genome shipped in the package (evolution/behaviours/)."""

from __future__ import annotations

import os

import numpy as np

from dog.controller import ControllerSpec

from .tasks import get_task, with_cpg_feedback, with_servo_strength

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


def behaviour_log(what: str):
    """The generation log (log.jsonl) of a run directory or of a shipped behaviour, or None."""
    for p in (os.path.join(what, "log.jsonl"), os.path.join(SHIPPED, f"{what}.log.jsonl")):
        if os.path.isfile(p):
            return p
    return None


def load_behaviour(what: str):
    """(task, ControllerSpec, genome) of a behaviour."""
    path = behaviour_path(what)
    try:
        with np.load(path) as z:
            spec = ControllerSpec(hidden=tuple(int(h) for h in z["hidden"]),  # files without it: the extended one
                                  interface=str(z["interface"]) if "interface" in z.files else "extended")
            task, genome = get_task(str(z["task"])), np.asarray(z["genome"], float)
            if "motor_strength" in z.files:  # the body of an actuator study's run (EvolveConfig.motor_strength)
                task = with_servo_strength(task, float(z["motor_strength"]))
            if "cpg_feedback" in z.files:  # evolved with the CPG's load feedback (EvolveConfig.cpg_feedback)
                task = with_cpg_feedback(task, float(z["cpg_feedback"]))
    except (KeyError, OSError, ValueError) as e:
        raise ValueError(f"{path}: not a behaviour file ({e})") from None
    if genome.shape != (spec.genome_length,):
        raise ValueError(f"{path}: the genome ({genome.size} values) does not fit its controller (hidden "
                         f"{spec.hidden}: {spec.genome_length} values)")
    if not np.all(np.isfinite(genome)):
        raise ValueError(f"{path}: the genome holds {int(np.sum(~np.isfinite(genome)))} NaN or infinite value(s)")
    return task, spec, genome


def manifest() -> dict:
    """SHIPPED/manifest.json: per shipped behaviour, how it was evolved and its measured outcomes."""
    import json

    path = os.path.join(SHIPPED, "manifest.json")
    if not os.path.exists(path):
        return {}
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def write_manifest(folder: str, m: dict) -> None:
    """``folder``/manifest.json, atomically."""
    import json

    tmp = os.path.join(folder, f"manifest.json.tmp{os.getpid()}")
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(m, f, indent=1, sort_keys=True)
        f.write("\n")
    os.replace(tmp, os.path.join(folder, "manifest.json"))


def ship(run_dir: str, command: str) -> dict:
    """Copy a run's best genome into the package as its task's behaviour and record, in the manifest,
    the command that made it and how long it took; ``python -m evolution.record NAME`` then measures
    its success on drawn starts (for maintainers)."""
    import json
    import shutil

    task, _, _ = load_behaviour(run_dir)
    summary_path = os.path.join(run_dir, "summary.json")
    if os.path.exists(summary_path):
        with open(summary_path, encoding="utf-8") as f:
            summary = json.load(f)
    else:  # a run still going (or stopped): its best so far, as of the last logged generation
        with open(os.path.join(run_dir, "log.jsonl"), encoding="utf-8") as f:
            last = json.loads([ln for ln in f if ln.strip()][-1])
        summary = {"generations": last["generation"], "evaluations": last["evaluations"], "wall_s": last["elapsed_s"]}
    os.makedirs(SHIPPED, exist_ok=True)
    shutil.copyfile(os.path.join(run_dir, "best.npz"), os.path.join(SHIPPED, f"{task.name}.npz"))
    shutil.copyfile(os.path.join(run_dir, "log.jsonl"), os.path.join(SHIPPED, f"{task.name}.log.jsonl"))
    entry = {"command": command, "generations": summary["generations"], "evaluations": summary["evaluations"],
             "wall_s": summary["wall_s"]}
    m = manifest()
    m[task.name] = entry
    write_manifest(SHIPPED, m)
    return entry
