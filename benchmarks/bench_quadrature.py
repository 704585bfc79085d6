"""The drag of triangles cut by the waterline: one point per sub-triangle (the law before the
fourteenth session) and one point per fluid (the corner piece, and the quad at its area centroid:
the law now), each against a fine quadrature of the same pointwise law over each part (every piece
split into 4^levels triangles). The quadruped in random poses across the surface with random
velocities, drawn as tests/tiphys/test_fluid_law.py draws them, with the law's drag
(tests/tiphys/scenes.py). Prints JSON per seed: the cut triangles, and per rule the largest error
of a body's summed cut-triangle drag force over the largest such force. Accuracy, not speed:
numpy, a few minutes.

    python -m benchmarks.bench_quadrature [--seeds 6] [--levels 5]
"""

import argparse
import json

import numpy as np

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import tiphys
from tests.tiphys.scenes import QUADRUPED, fluid_drag, random_quadruped_state
from tiphys.water import surface_triangles


def area_centroid(xs):
    """A triangle's area and centroid."""
    return 0.5 * np.linalg.norm(np.cross(xs[1] - xs[0], xs[2] - xs[0])), xs.mean(axis=0)


def subdivide(xs, levels):
    """The triangle xs split into 4^levels similar ones."""
    tris = [xs]
    for _ in range(levels):
        new = []
        for a, b, c in tris:
            ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
            new += [np.array(t) for t in ([a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca])]
        tris = new
    return tris


def errors(model, water, seed, levels):
    tri, _, body_tri, _ = surface_triangles(model, water.resolution)
    sim = tiphys.Simulator(model, 1, water=water)
    random_quadruped_state(sim, seed, water.level + 0.02)
    pos, xmat, com, vel = (a[0].astype(float) for a in (sim.body_pos(), sim.body_xmat(), sim.body_com(),
                                                        sim.body_velocity()))
    err = {"per_sub_triangle": 0.0, "per_fluid": 0.0}
    scale, ncut = 0.0, 0
    for b in range(1, model.nbody):
        om, vcm = vel[b, :3], vel[b, 3:]
        v0 = vcm - np.cross(om, com[b])
        media = {True: (om, v0, np.asarray(water.current, float), water.density, water.cd, water.cf, water.linear),
                 False: (om, v0, np.zeros(3), water.air_density, water.cd, water.cf, 0.0)}
        tot = {"per_sub_triangle": np.zeros(3), "per_fluid": np.zeros(3), "fine": np.zeros(3)}
        for t in range(body_tri[b, 0], body_tri[b, 0] + body_tri[b, 1]):
            x = tri[t].reshape(3, 3) @ xmat[b].T + pos[b]
            d = water.level - x[:, 2]
            wet = d > 0
            if wet.all() or not wet.any():
                continue
            ncut += 1
            an = np.cross(x[1] - x[0], x[2] - x[0])
            n = an / np.linalg.norm(an)
            a = int(np.flatnonzero(wet if wet.sum() == 1 else ~wet)[0])
            bb, c = (a + 1) % 3, (a + 2) % 3
            pab = x[a] + d[a] / (d[a] - d[bb]) * (x[bb] - x[a])
            pac = x[a] + d[a] / (d[a] - d[c]) * (x[c] - x[a])
            corner, q1, q2 = np.array([x[a], pab, pac]), np.array([pab, x[bb], x[c]]), np.array([pab, x[c], pac])
            for xs, w in ((corner, wet[a]), (q1, not wet[a]), (q2, not wet[a])):
                A, xc = area_centroid(xs)
                tot["per_sub_triangle"] += fluid_drag(A, n, xc, *media[bool(w)])[0]
                for s in subdivide(xs, levels):
                    A, xc = area_centroid(s)
                    tot["fine"] += fluid_drag(A, n, xc, *media[bool(w)])[0]
            (A1, x1), (A2, x2), (A3, x3) = (area_centroid(xs) for xs in (corner, q1, q2))
            tot["per_fluid"] += fluid_drag(A1, n, x1, *media[bool(wet[a])])[0]
            tot["per_fluid"] += fluid_drag(A2 + A3, n, (A2 * x2 + A3 * x3) / (A2 + A3), *media[not wet[a]])[0]
        for k in err:
            err[k] = max(err[k], np.abs(tot[k] - tot["fine"]).max())
        scale = max(scale, np.abs(tot["fine"]).max())
    return {"seed": seed, "cut_triangles": ncut, **{k: round(v / scale, 6) for k, v in err.items()}}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--levels", type=int, default=5)
    args = ap.parse_args()
    with stdout_to_stderr():
        tiphys.init("cpu")
    model = tiphys.load_mjcf(QUADRUPED)
    water = tiphys.Water(level=0.2, current=(0.1, -0.05, 0.0), linear=2.0)
    rows = [errors(model, water, seed, args.levels) for seed in range(args.seeds)]
    print(json.dumps({"benchmark": "cut-triangle drag quadrature", "levels": args.levels, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
