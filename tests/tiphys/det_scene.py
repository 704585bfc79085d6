"""Run a contact-rich scene and print a hash of the final state (used by the determinism test).

Usage: python -m tests.tiphys.det_scene THREADS N_WORLDS
"""

import hashlib
import sys

import numpy as np

import tiphys


def scene(n_worlds: int):
    b = tiphys.ModelBuilder(timestep=0.002)
    b.add_ground(friction=0.8)
    for k in range(3):
        body = b.add_body(pos=(0.3 * k, 0, 0.3 + 0.2 * k), quat=(0.9, 0.1 * k, 0.3, 0.1))
        b.add_free_joint(body)
        b.add_geom(body, ("box", "capsule", "sphere")[k], size=((0.1, 0.08, 0.05), (0.05, 0.1), (0.07,))[k])
        arm = b.add_body(body, pos=(0.1, 0, 0))
        j = b.add_hinge(arm, axis=(0, 1, 0), range=(-1, 1))
        b.add_geom(arm, "capsule", size=(0.02, 0.08), pos=(0.08, 0, 0), quat=(0.7071, 0, 0.7071, 0))
        b.add_position_actuator(j, kp=10.0, kv=0.2)
    sim = tiphys.Simulator(b.finalize(), n_worlds)
    rng = np.random.default_rng(3)
    sim.set_qvel(rng.normal(size=(n_worlds, sim.model.nv)))
    sim.set_ctrl(rng.uniform(-1, 1, size=(n_worlds, sim.model.nu)))
    return sim


if __name__ == "__main__":
    threads, n = int(sys.argv[1]), int(sys.argv[2])
    tiphys.init("cpu", threads=threads)
    sim = scene(n)
    sim.step(300)
    print(hashlib.sha256(np.ascontiguousarray(sim.qpos()).tobytes() + sim.qvel().tobytes()).hexdigest())
