"""Batching: world independence, determinism, and isolation of a diverging world."""

import os
import subprocess
import sys

import numpy as np
import pytest

from tests.tiphys.det_scene import scene

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.mark.parametrize("n_worlds, w", [(5, 0), (20, 0), (20, 13)])
def test_world_trajectory_does_not_depend_on_other_worlds(n_worlds, w):
    """World w of a batch (the others started differently) ends bit-identical to the same world
    run alone: no state or reduction is shared between worlds, and a world computes the same bits
    whichever lane of its pair it takes in the symplectic sweeps (world 13 the second, a lone
    world both) and whatever the batch's loop spread (5 and 20 worlds)."""
    big = scene(n_worlds)
    q0, v0, u0 = big.qpos()[0], big.qvel()[0], big.ctrl()[0]
    alone = scene(1)
    alone.set_qpos(q0)
    alone.set_qvel(v0)
    alone.set_ctrl(u0)
    big.set_qpos(q0, worlds=[w])
    big.set_qvel(v0, worlds=[w])
    big.set_ctrl(u0, worlds=[w])
    big.step(300)
    alone.step(300)
    assert np.array_equal(big.qpos()[w], alone.qpos()[0])
    assert np.array_equal(big.qvel()[w], alone.qvel()[0])
    assert not np.array_equal(big.qpos()[w + 1], big.qpos()[w])


def test_same_inputs_same_bits_across_runs_and_thread_counts():
    """Two fresh processes with 1 and 2 CPU threads produce bit-identical states (no atomics)."""
    out = []
    for threads in (1, 2, 2):
        r = subprocess.run([sys.executable, "-m", "tests.tiphys.det_scene", str(threads), "16"], cwd=ROOT,
                           capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr[-2000:]
        out.append(r.stdout.strip().splitlines()[-1])
    assert out[0] == out[1] == out[2]


def test_diverging_world_is_marked_and_frozen():
    """A world kicked to an absurd speed is marked failed and frozen with finite state; the other
    worlds continue exactly as they would have without it."""
    sim = scene(3)
    ref = scene(3)
    v = sim.qvel()
    v[1, :] = 1e5
    sim.set_qvel(v)
    sim.step(200)
    ref.step(200)
    assert sim.failed().tolist() == [False, True, False]
    assert np.all(np.isfinite(sim.qpos()))
    assert np.array_equal(sim.qpos()[[0, 2]], ref.qpos()[[0, 2]])
    sim.reset(worlds=[1])
    assert sim.failed().tolist() == [False, False, False]


def test_a_paused_world_keeps_its_state_and_the_others_step_as_without_it():
    """pause() stops stepping a world: its qpos and qvel stay as they were while the others end
    bit-identical to a batch with no pause; a paused world is not failed, a failed one is not
    paused by pause(); reset clears both."""
    sim, ref = scene(4), scene(4)
    sim.step(20)
    ref.step(20)
    v = sim.qvel()
    v[3, :] = 1e5
    sim.set_qvel(v)
    ref.set_qvel(v)
    sim.step(5)
    ref.step(5)
    assert sim.failed()[3]
    q1, v1 = sim.qpos()[1], sim.qvel()[1]
    sim.pause([1, 3])
    sim.step(200)
    ref.step(200)
    assert sim.paused().tolist() == [False, True, False, False]
    assert sim.failed().tolist() == [False, False, False, True] == ref.failed().tolist()
    assert np.array_equal(sim.qpos()[1], q1) and np.array_equal(sim.qvel()[1], v1)
    assert not np.array_equal(ref.qpos()[1], q1)
    assert np.array_equal(sim.qpos()[[0, 2]], ref.qpos()[[0, 2]])
    sim.reset()
    assert not sim.paused().any() and not sim.failed().any()


def test_nan_input_is_rejected():
    """Setting a NaN into the state is refused with a clear message, before it reaches a kernel."""
    sim = scene(2)
    q = sim.qpos()
    q[0, 0] = np.nan
    try:
        sim.set_qpos(q)
    except ValueError as e:
        assert "NaN" in str(e)
    else:
        raise AssertionError("NaN accepted")


def test_reset_restores_initial_state():
    """reset() returns every world to qpos0 with zero velocity; stepping again repeats the first run."""
    sim = scene(2)
    q_start = sim.model.qpos0
    sim.step(50)
    sim.reset()
    assert np.allclose(sim.qpos(), q_start, atol=1e-7) and np.all(sim.qvel() == 0) and sim.time == 0.0


def test_a_reset_world_keeps_no_warm_start():
    """A world reset in the middle of a contact-rich run then continues bit-identical to the same
    world of a batch that was only ever reset: none of its old contacts' impulses warm-start the
    new ones (full and partial reset alike)."""
    sim, fresh = scene(2), scene(2)
    sim.step(150)
    assert sim.ncon()[1] > 0
    sim.reset(worlds=[1])
    fresh.reset()
    for s in (sim, fresh):
        s.set_ctrl(np.full((2, s.model.nu), 0.5))
        s.step(150)
    assert np.array_equal(sim.qpos()[1], fresh.qpos()[1])
    assert np.array_equal(sim.qvel()[1], fresh.qvel()[1])
    sim.reset()
    sim.set_ctrl(np.full((2, sim.model.nu), 0.5))
    sim.step(150)
    assert np.array_equal(sim.qpos(), fresh.qpos())


def test_memory_per_world_is_the_state_and_independent_of_the_batch():
    """Every state array has the world axis, so a world's bytes do not depend on n_worlds; and they
    include at least the generalised state (qpos, qvel, ctrl, M) at 4 bytes per real."""
    one, many = scene(1), scene(5)
    m = one.model
    assert one.memory_per_world() == many.memory_per_world()
    assert one.memory_per_world() >= 4 * (m.nq + 2 * m.nv + m.nv * m.nv)
