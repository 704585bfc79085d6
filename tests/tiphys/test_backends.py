"""The CPU and the GPU backend run the same kernels; what differs is the world loop's shape (the CPU
spreads it over >= 4096 iterations, a GPU runs one iteration per world) and the float rounding.

The stated tolerance for CPU against GPU (f32), after 250 steps (0.5 s) of 8 dogs from jittered
stands with open-loop servo commands: the median world's largest qpos difference below 1e-3 (m or
rad) and every world's below 0.1. Contact dynamics are chaotic: a contact that starts one step
earlier in one world moves it by centimetres, so the bound is on the median, with a loose cap
that still catches a world doing something else. The same bound holds on the CPU between f32 and
f64 (measured: median 1.4e-5, worst world 0.024), the check of rounding sensitivity that needs no
GPU. Evolution's outcomes are compared per backend, never across.
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import tiphys
from dog.build import build_dog

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
N_WORLDS, N_STEPS, MEDIAN_TOL, WORST_TOL = 8, 250, 1e-3, 0.1


def _agree(a, b):
    err = np.abs(a - b).max(axis=1)  # per world
    assert np.median(err) < MEDIAN_TOL and err.max() < WORST_TOL, f"per-world max |dqpos|: {np.round(err, 5)}"


def scenario_code(arch, precision, args="") -> str:
    """Python source for a fresh interpreter at the repository root: ``q = scenario(args)`` on
    ``arch`` in ``precision`` (also what tests/precompile.py compiles the f64 and the one-lane
    step kernels with)."""
    return (f"import json, sys, tiphys; tiphys.init({arch!r}, precision={precision!r}); "
            f"sys.path.insert(0, 'tests/tiphys'); from test_backends import scenario; q = scenario({args}); ")


def _in_subprocess(tmp_path, arch, precision):
    out = tmp_path / f"{arch}-{precision}.json"
    code = scenario_code(arch, precision) + f"json.dump(q.tolist(), open({str(out)!r}, 'w'))"
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    return np.array(json.load(open(out)))


def scenario(spread=None, lanes=None) -> np.ndarray:
    """qpos (N_WORLDS, nq) after N_STEPS of the report's dog, each world from its own jittered stand
    with its own sinusoidal servo commands; ``spread`` overrides the CPU world-loop spread,
    ``lanes`` the number of worlds a loop iteration steps together."""
    m = build_dog()
    sim = tiphys.Simulator(m, N_WORLDS, iterations=10)
    if spread is not None:
        sim._spread = spread
    if lanes is not None:
        sim._lanes = lanes
    rng = np.random.default_rng(7)
    q0 = np.tile(np.asarray(m.keyframe("stand")["qpos"], float), (N_WORLDS, 1))
    q0[:, 7:] += rng.normal(0.0, 0.05, q0[:, 7:].shape)
    sim.set_qpos(q0)
    phase = rng.uniform(0, 2 * np.pi, (N_WORLDS, m.nu))
    for k in range(N_STEPS // 10):
        sim.set_ctrl(0.6 * np.sin(2 * np.pi * 2.0 * k * 10 * m.timestep + phase))
        sim.step(10)
    assert not sim.failed().any()
    return sim.qpos()


def test_the_world_loop_shape_does_not_change_the_results():
    """On the CPU, running the world loop the GPU's way (one iteration per world, spread 1, one
    world per iteration) instead of spread over 4096 iterations with worlds in pairs gives
    bit-identical trajectories: each world is one serial thread either way, with no atomics and
    no cross-world reductions, and a pair's lanes each compute what a lone world does."""
    if tiphys.runtime.backend.current_arch() != "cpu":
        pytest.skip("the spread exists only on the CPU backend")
    assert np.array_equal(scenario(spread=1, lanes=1), scenario())


def test_f32_and_f64_agree_within_the_stated_tolerance(tmp_path):
    """Rounding sensitivity without a GPU: the scenario in f32 (this process) and in f64 (a
    subprocess) agree within the tolerance stated for CPU against GPU."""
    if tiphys.runtime.backend.current_arch() != "cpu":
        pytest.skip("the CPU check; on a GPU the next test compares with the CPU directly")
    _agree(scenario(), _in_subprocess(tmp_path, "cpu", "f64"))


@pytest.mark.gpu
def test_gpu_trajectories_match_the_cpu_within_the_stated_tolerance(tmp_path):
    """The same scenario on this (GPU) backend and on the CPU, in a subprocess, agree within the
    stated tolerance."""
    _agree(scenario(), _in_subprocess(tmp_path, "cpu", "f32"))
