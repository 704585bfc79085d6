"""Bit check for engine work: the report's dog's final state after a contact-rich run, as a hash.

An optimisation of the step that should not change the numbers is checked by running this on
the commit before and after it: the hashes must be equal. Taichi compiles with fast-math, so the
same arithmetic written in another place can round differently, and the shipped behaviours'
recorded outcomes (tests/evolution/test_shipped*.py) depend on every rounding. 64 dogs, 2,000
steps with the dog's 10 PGS iterations, bench_core's open-loop controls at three times their
amplitude (contacts, self-collision and joint limits all active). Prints JSON.

    python -m benchmarks.bench_bitcheck [--save FILE.npy]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import warnings

import numpy as np

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import tiphys

from .bench_core import controls


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--save", help="also write the final (qpos, qvel) array here, to diff two commits")
    a = ap.parse_args(argv)
    with stdout_to_stderr():
        tiphys.init("cpu", threads=2)
    from dog.build import build_dog

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = build_dog(ground=True)
    W, N = 64, 2000
    sim = tiphys.Simulator(m, W, iterations=10)
    u = controls(m, W, N, m.timestep)
    for k in range(0, N, 10):
        sim.set_ctrl(u[:, k] * 3.0)
        sim.step(10)
    state = np.concatenate([sim.qpos(), sim.qvel()], axis=1)
    if a.save:
        np.save(a.save, state)
    print(json.dumps({"benchmark": "bit check", "n_worlds": W, "steps": N, "failed": int(sim.failed().sum()),
                      "mean_contacts": float(sim.ncon().mean()),
                      "sha256": hashlib.sha256(np.ascontiguousarray(state).tobytes()).hexdigest()}, indent=1))


if __name__ == "__main__":
    main()
