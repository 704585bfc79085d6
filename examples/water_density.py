"""A shipped swimming behaviour in salt water and in fresh water: evaluate it with the water's
density changed (per world, one batch) and print its outcomes.

    python examples/water_density.py swim-to-light --densities 1000,1025,1100
"""

import argparse

import numpy as np

import tiphys
from evolution.ablate import PhysicsHooks
from evolution.behaviours import load_behaviour
from evolution.evaluate import Evaluator, outcome


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("behaviour", help="a shipped name or a run directory of a water task")
    ap.add_argument("--densities", default="1000,1025,1100", help="kg/m^3")
    a = ap.parse_args(argv)
    tiphys.init("cpu")
    task, spec, genome = load_behaviour(a.behaviour)
    if task.env != "water":
        raise SystemExit(f"{a.behaviour}: a {task.env} behaviour; give a water one")
    rho = [float(x) for x in a.densities.split(",")]
    conds = task.evaluate * len(rho)  # every evaluation condition at every density
    ev = Evaluator(task, 1, spec, conditions=conds)
    hooks = PhysicsHooks([{"water_density": r} for r in rho for _ in task.evaluate])
    acc = ev.run(np.asarray(genome)[None], hooks=hooks)
    q, failed = ev.worlds.sim.qpos(), ev.worlds.sim.failed()
    out = {}
    for w, r in enumerate(r for r in rho for _ in task.evaluate):
        m = outcome(task, acc[w], ev.start_q[w], q[w], failed[w])
        out.setdefault(r, []).append(m)
    for r, ms in out.items():
        mean = {k: np.mean([m[k] for m in ms]) for k in ("success", "afloat", "final_distance")}
        print(f"density {r:6.0f} kg/m^3: success {mean['success']:.2f}, afloat {mean['afloat']:.2f}, "
              f"final distance {mean['final_distance']:.2f} m")
    return out


if __name__ == "__main__":
    main()
