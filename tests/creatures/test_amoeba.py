"""The slime-mould swarm (creatures/amoeba.py) and its task: a cell crawls as an overdamped body
does (its speed and turning rate against the drag law, its transient against the implicit step's),
cells and the fence push back in contact, its sensors read the goal, the others and the ranges in
its own frame, and the drawn starts keep the fence between the swarm and its goal."""

import numpy as np

import tiphys
from creatures import amoeba as A
from creatures.tasks import get_task


def _sim(n, xy, yaw=0.0):
    """n worlds with the cells at xy (N_CELLS, 2), all heading ``yaw``."""
    m = A.build()
    sim = tiphys.Simulator(m, n)
    q = np.concatenate([np.asarray(xy, float), np.full((A.N_CELLS, 1), yaw)], axis=1).reshape(-1)
    sim.set_qpos(np.tile(q, (n, 1)))
    return m, sim


def _row(n=A.N_CELLS, y=-1.5, gap=0.5):
    return np.stack([gap * (np.arange(n) - n / 2), np.full(n, y)], axis=1)


def test_a_cell_crawls_at_traction_over_drag_and_turns_at_torque_over_spin_drag():
    """Both pseudopods pulling u: the cell's speed after one drag time m / DRAG is the implicit
    step's TOP_SPEED u (1 - (1 + h DRAG / m)^-n) within 0.1% (and the continuous (1 - 1/e) within
    4%); after 3 s it crawls at TOP_SPEED u within 0.1%, along its heading. One forward and one back:
    it turns at TOP_SPIN u, clockwise when the left pulls forward, within 0.1%, without moving off."""
    m, sim = _sim(2, _row(), yaw=np.deg2rad(30))
    u = 0.6
    out = np.zeros((2, A.N_CELLS, 2))
    out[0] = u
    out[1, :, 0], out[1, :, 1] = u, -u
    sim.set_ctrl(A.controls(out.reshape(-1, 2)))
    n = int(round(A.MASS / A.DRAG / m.timestep))
    sim.step(n)
    xy, yaw, v, spin = A.cell_state(sim)
    speed = np.linalg.norm(v[0], axis=1)
    implicit = A.TOP_SPEED * u * (1 - (1 + m.timestep * A.DRAG / A.MASS) ** -n)
    np.testing.assert_allclose(speed, implicit, rtol=1e-3)
    np.testing.assert_allclose(speed, A.TOP_SPEED * u * (1 - np.exp(-1)), rtol=0.04)
    sim.step(300)
    xy, yaw, v, spin = A.cell_state(sim)
    np.testing.assert_allclose(v[0], np.tile(A.TOP_SPEED * u * np.array([np.cos(np.pi / 6), 0.5]), (A.N_CELLS, 1)),
                               rtol=1e-3)
    np.testing.assert_allclose(spin[1], -A.TOP_SPIN * u, rtol=1e-3)
    np.testing.assert_allclose(xy[1], _row(), atol=1e-6)


def test_cells_and_the_fence_push_back():
    """Two cells crawling into each other at full stop within 3 mm of touching (their centres 2
    RADIUS apart less 3 mm, or more); a cell crawling at the fence stops at its face, its centre
    RADIUS off it within 3 mm, and every cell stays in the plane at its start height."""
    xy = _row()
    xy[:2] = [[-0.3, -1.5], [0.3, -1.5]]
    xy[2] = [0.0, -0.5]  # heads for the fence along +y
    m, sim = _sim(1, xy)
    q = sim.qpos()
    q[0, 3 * 1 + 2], q[0, 3 * 2 + 2] = np.pi, np.pi / 2  # the second faces the first; the third the fence
    sim.set_qpos(q)
    out = np.zeros((A.N_CELLS, 2))
    out[:3] = 1.0
    sim.set_ctrl(A.controls(out))
    sim.step(600)
    p, _, _, _ = A.cell_state(sim)
    assert np.linalg.norm(p[0, 0] - p[0, 1]) >= 2 * A.RADIUS - 3e-3
    assert abs(p[0, 2, 1] - (A.FENCE[1] - A.RADIUS)) < 3e-3
    np.testing.assert_allclose(sim.body_pos()[0, 1:, 2], A.RADIUS, atol=1e-9)


def test_sensors_read_the_goal_the_others_and_the_ranges_in_the_cells_frame():
    """A cell facing +y with the goal 2 m along world +x reads the goal's direction (0, -1), its
    distance 2/3, no speed or spin; the others' centroid in its frame, clipped to 1 m; its middle
    ray sees the fence at its distance less RADIUS, the slanted ones at theirs from the cell's rim;
    outputs u give pulls of TRACTION u."""
    xy = _row(y=-1.5, gap=0.5)
    xy[0] = [0.0, -0.5]  # the fence 0.45 m ahead of it (its face at y = -0.05)
    m, sim = _sim(1, xy, yaw=np.pi / 2)
    x = A.observe(sim, np.array([[2.0, -0.5]])).reshape(A.N_CELLS, A.N_INPUTS)
    np.testing.assert_allclose(x[0, :3], [0.0, -1.0, 2.0 / 3.0], atol=1e-6)
    np.testing.assert_allclose(x[:, 3:6], 0.0, atol=1e-9)
    others = (xy[1:].mean(axis=0) - xy[0])
    others = np.array([others[1], -others[0]])
    np.testing.assert_allclose(x[0, 6:8], others / max(1.0, np.linalg.norm(others)), atol=1e-6)
    up = np.cos(A.RAY_ANGLES)  # each ray's rise towards the fence, per metre along it
    np.testing.assert_allclose(x[0, 8:] * A.RANGE, (0.45 - A.RADIUS * up) / up, atol=1e-4)
    u = np.array([[-1.0, 0.25]])
    w = A.controls(np.repeat(u, A.N_CELLS, axis=0))[0, :2]
    np.testing.assert_allclose(A.TRACTION * w * np.abs(w), A.TRACTION * u[0])


def test_starts_keep_the_fence_between_the_swarm_and_its_goal():
    """500 drawn starts: every cell within the patch's diameter of the swarm's mean position and
    none touching another, all behind the fence, the goal beyond it, the line from the swarm's mean
    to the goal crossing the fence's line within the fence; the same seed and stream give the same
    starts."""
    task = get_task("amoebas-to-goal")
    s = task.draw(500, 0, "train", generation=2)
    centre = s.xy.mean(axis=1, keepdims=True)
    assert np.linalg.norm(s.xy - centre, axis=-1).max() <= 2 * task.patch
    gaps = np.linalg.norm(s.xy[:, :, None] - s.xy[:, None], axis=-1) + 10 * np.eye(A.N_CELLS)
    assert gaps.min() >= 2 * A.RADIUS
    assert s.xy[..., 1].max() < A.FENCE[1] - A.RADIUS and s.goal[:, 1].min() > A.FENCE[3]
    c = centre[:, 0]
    x_at_line = c[:, 0] + (s.goal[:, 0] - c[:, 0]) * (0 - c[:, 1]) / (s.goal[:, 1] - c[:, 1])
    assert np.all(np.abs(x_at_line) < A.FENCE[2])
    np.testing.assert_array_equal(task.draw(500, 0, "train", generation=2).xy, s.xy)
