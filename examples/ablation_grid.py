"""An ablation grid driven from Python: how does a behaviour fare with weaker motors and less
ground friction? Every variant runs as worlds of one batch.

    python examples/ablation_grid.py walk --out ablation-walk [--seeds 3]
"""

import argparse

import tiphys
from evolution import ablate
from evolution.behaviours import load_behaviour


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("behaviour", help="a shipped name or a run directory")
    ap.add_argument("--out", default="ablation")
    ap.add_argument("--seeds", type=int, default=3)
    a = ap.parse_args(argv)
    tiphys.init("cpu")
    task, spec, genome = load_behaviour(a.behaviour)
    grid = ablate.parse_grid(["motor_strength=0.5,1", "ground_friction=0.3,1"])
    rows = ablate.ablate_behaviour(task, spec, genome, grid, seeds=a.seeds)
    res = ablate.write_outputs(a.out, task, grid, rows, "re-evaluated", a.behaviour)
    for s in res["summary"]:
        print(f"{s['cell']:<40} success {s['success']:.2f}  {res['metric']} {s[res['metric']]:.3g}")
    return res


if __name__ == "__main__":
    main()
