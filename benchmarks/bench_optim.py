"""Optimiser benchmark: evaluations to reach a target on standard functions, CMA-ES as the reference.

Functions (minimum 0): sphere, rotated ellipsoid (condition 1e6), Rosenbrock, Rastrigin; in 10 and
30 dimensions, bounds [-5, 5] (optimum shifted off the centre for all but Rosenbrock). Target 1e-8
(Rastrigin: 1e-8 too, i.e. the global optimum). Prints JSON: for each function, dimension and
optimiser, the median evaluations to target over the seeds (null if the budget ran out), the success
rate, and the ratio to CMA-ES.

    python -m benchmarks.bench_optim [--dims 10,30] [--seeds 3] [--budget 200000]
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from evolution.optim import make_optimizer


def functions(dim, rng):
    Q, _ = np.linalg.qr(rng.normal(size=(dim, dim)))
    scale = 1e6 ** (np.arange(dim) / max(dim - 1, 1))
    shift = rng.uniform(-2, 2, dim)
    return {
        "sphere": lambda X: np.sum((X - shift) ** 2, axis=1),
        "rotated_ellipsoid": lambda X: np.sum(scale * ((X - shift) @ Q.T) ** 2, axis=1),
        "rosenbrock": lambda X: np.sum(100 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1 - X[:, :-1]) ** 2, axis=1),
        "rastrigin": lambda X: 10 * dim + np.sum((X - shift) ** 2 - 10 * np.cos(2 * np.pi * (X - shift)), axis=1),
    }


CONFIGS = {"rcga_arex_jgg": ("rcga", {}), "rcga_rex_jgg": ("rcga", {"crossover": "rex"}),
           "rcga_undx_mgg": ("rcga", {"crossover": "undx", "generation": "mgg"}),
           "pso": ("pso", {}), "cma": ("cma", {})}


def evals_to_target(name, kw, f, dim, seed, target, budget):
    opt = make_optimizer(name, dim, seed=seed, bounds=(-5, 5), **kw)
    while opt.evaluations < budget:
        X = opt.ask()
        opt.tell(X, f(X))
        if opt.best[1] <= target:
            return opt.evaluations
    return None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dims", default="10,30")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--budget", type=int, default=200_000)
    ap.add_argument("--target", type=float, default=1e-8)
    ap.add_argument("--functions", default="sphere,rotated_ellipsoid,rosenbrock,rastrigin")
    a = ap.parse_args(argv)
    out = {"benchmark": "optimisers", "target": a.target, "budget": a.budget, "seeds": a.seeds, "results": []}
    for dim in (int(d) for d in a.dims.split(",")):
        fns = functions(dim, np.random.default_rng(dim))
        for fname in a.functions.split(","):
            row = {"function": fname, "dim": dim}
            for cname, (oname, kw) in CONFIGS.items():
                runs = [evals_to_target(oname, kw, fns[fname], dim, s, a.target, a.budget) for s in range(a.seeds)]
                ok = [r for r in runs if r is not None]
                row[cname] = {"median_evals": int(np.median(ok)) if ok else None, "success": len(ok) / len(runs)}
            ref = row["cma"]["median_evals"]
            for cname in CONFIGS:
                m = row[cname]["median_evals"]
                row[cname]["ratio_to_cma"] = round(m / ref, 2) if m and ref else None
            out["results"].append(row)
            print(json.dumps(row), file=sys.stderr)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
