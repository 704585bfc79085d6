"""The report's dog standing in shallow water, stepped by the fused kernel and by the stage kernels.

Usage: python -m tests.tiphys.stages_scene   (prints JSON; tests/tiphys/test_stages.py)

Taichi compiles with fast math by default, which lets LLVM reassociate and fuse a kernel's
floating-point operations in whatever way suits the code around them: the fused kernel and the
stage kernels, which inline the same functions into different surroundings, then round a few
operations differently (measured: one ulp in the first step's momentum). Without fast math
(``TI_FAST_MATH=0``, set here before Taichi starts) each operation is rounded as written, so the
two must agree bit for bit if they do the same arithmetic in the same order.
"""

import json
import os

import numpy as np

N_WORLDS, N_STEPS = 4, 60


def run(stages: bool) -> dict:
    """The final state of every world after N_STEPS, and what the scene exercised."""
    import tiphys
    from dog.build import build_dog

    m = build_dog()
    probe = tiphys.Simulator(m, 1)
    probe.set_keyframe("stand")
    level = float(probe.body_pos()[0, 1, 2])  # the waterline through the trunk
    sim = tiphys.Simulator(m, N_WORLDS, iterations=10, water=tiphys.Water(level=level), stages=stages)
    rng = np.random.default_rng(11)
    q0 = np.tile(np.asarray(m.keyframe("stand")["qpos"], float), (N_WORLDS, 1))
    q0[:, 7:] += rng.normal(0.0, 0.05, q0[:, 7:].shape)
    sim.set_qpos(q0)
    before = {k: a.to_numpy() for k, a in sim.all_arrays()[1].items()}
    sim.compile()
    kept = all(np.array_equal(before[k], a.to_numpy()) for k, a in sim.all_arrays()[1].items())
    phase = rng.uniform(0, 2 * np.pi, (N_WORLDS, m.nu))
    ncon, cut = 0, 0
    for k in range(N_STEPS // 10):
        sim.set_ctrl(0.6 * np.sin(2 * np.pi * 2.0 * k * 10 * m.timestep + phase))
        sim.step(10)
        ncon = max(ncon, int(sim.ncon().min()))
        cut = max(cut, int(sim.waterline_triangles().min()))
    return {"state": np.concatenate([sim.qpos(), sim.qvel(), sim.submerged_fraction(), sim.actuator_force()],
                                    axis=1).tolist(),
            "failed": int(sim.failed().sum()), "contacts": ncon, "cut": cut, "compile_kept_state": kept}


def main() -> None:
    os.environ["TI_FAST_MATH"] = "0"
    import tiphys

    tiphys.init("cpu")
    fused, staged = run(False), run(True)
    a, b = np.array(fused["state"]), np.array(staged["state"])
    print(json.dumps({"identical": bool(np.array_equal(a, b)), "max_diff": float(np.abs(a - b).max()),
                      "failed": fused["failed"] + staged["failed"], "contacts": fused["contacts"],
                      "cut": fused["cut"], "moved": float(np.abs(a[:, :7] - a[:1, :7]).max()),
                      "compile_kept_state": fused["compile_kept_state"] and staged["compile_kept_state"]}))


if __name__ == "__main__":
    main()
