"""The slime-mould amoebas: a swarm of N_CELLS cells crawling on a slime-covered floor towards a
goal, with a fence across the middle of the field (a static wall, a geom of the world).

A cell is a sphere crawling in the plane: each has its own planar joints (a slide along the
world's x, one along its y, a hinge about z), so it neither rolls nor lifts. Cells move as cells
do, in the overdamped regime: the slime's viscous drag (the joints' damping, DRAG N s/m on each
slide and SPIN_DRAG N m s on the hinge) balances the traction of two pseudopods, one either side
of the cell's centre, each pulling along the cell's heading (thrust actuators with no reaction
torque) with up to TRACTION N: together they set the crawling speed, up to 2 TRACTION / DRAG, and
their difference turns the cell. Cells push on each other and on the fence through contacts.

Every cell runs the same controller (one genome per swarm). It reads, in its own frame: the
direction to the goal (a unit vector) and the distance (clipped to 3 m, over 3), its velocity
over TOP_SPEED, its turning rate over TOP_SPIN, where the other cells are (their centroid, clipped
to 1 m: the aggregation signal slime-mould cells follow) and five range sensors from 60 degrees
left to 60 degrees right (rays against the fence and the other cells, over RANGE); it sets its two
pseudopods' pulls in [-1, 1] of TRACTION (``controls``).
"""

from __future__ import annotations

import numpy as np

import tiphys

N_CELLS = 6
RADIUS = 0.06  # m
MASS = 0.2  # kg
DRAG = 2.0  # N s/m: the slime's drag on a crawling cell
SPIN_DRAG = 0.01  # N m s: on a turning one
TRACTION = 0.25  # N: a pseudopod's pull at full
PSEUDOPOD_Y = 0.04  # m: the pseudopods' offset either side of the centre
TOP_SPEED = 2 * TRACTION / DRAG  # 0.25 m/s with both pulling
TOP_SPIN = 2 * TRACTION * PSEUDOPOD_Y / SPIN_DRAG  # 2 rad/s with one forward, one back
FENCE = (-1.0, -0.05, 1.0, 0.05)  # the fence's footprint: x_min, y_min, x_max, y_max (m)
FENCE_H = 0.1  # m, half its height
RANGE = 1.0  # m: the range sensors' cutoff
RAY_ANGLES = np.deg2rad([-60, -30, 0, 30, 60])
TIMESTEP = 0.01
CONTROL_DT = 0.05
N_INPUTS, N_OUTPUTS = 8 + len(RAY_ANGLES), 2
NQ_CELL = 3  # each cell's qpos: x, y, yaw


def build() -> tiphys.Model:
    """The swarm on its floor with the fence; cell k's qpos is (x, y, yaw) at 3k..3k+2, its body k+1."""
    b = tiphys.ModelBuilder(timestep=TIMESTEP, gravity=(0.0, 0.0, -9.81))
    # collision classes: the floor (1) touches nothing here (the cells are held in the plane); the
    # cells and the fence (2) touch each other
    b.add_ground(friction=0.5)
    x0, y0, x1, y1 = FENCE
    b.add_geom(0, "box", size=((x1 - x0) / 2, (y1 - y0) / 2, FENCE_H), pos=((x0 + x1) / 2, (y0 + y1) / 2, FENCE_H),
               contype=2, conaffinity=2, name="fence", rgba=(0.55, 0.5, 0.45, 1.0))
    for k in range(N_CELLS):
        c = b.add_body(pos=(0.0, 0.0, RADIUS), name=f"cell{k}")
        b.add_slide(c, axis=(1, 0, 0), damping=DRAG, name=f"cell{k}_x")
        b.add_slide(c, axis=(0, 1, 0), damping=DRAG, name=f"cell{k}_y")
        b.add_hinge(c, axis=(0, 0, 1), damping=SPIN_DRAG, name=f"cell{k}_yaw")
        b.add_geom(c, "sphere", size=(RADIUS,), mass=MASS, friction=0.3, contype=2, conaffinity=2, name=f"cell{k}",
                   rgba=(0.85, 0.75, 0.2, 1.0))
        for side, y in (("left", PSEUDOPOD_Y), ("right", -PSEUDOPOD_Y)):
            b.add_thrust(c, pos=(0.0, y, 0.0), axis=(1, 0, 0), k=TRACTION, ctrlrange=(-1, 1),
                         name=f"cell{k}_{side}")
        for j, a in enumerate(RAY_ANGLES):
            b.add_rangefinder(c, pos=(RADIUS * np.cos(a), RADIUS * np.sin(a), 0.0), axis=(np.cos(a), np.sin(a), 0.0),
                              cutoff=RANGE, name=f"cell{k}_range{j}")
    return b.finalize()


def cell_state(sim: tiphys.Simulator) -> tuple:
    """(xy, yaw, v, spin): the cells' positions (n_worlds, N_CELLS, 2), headings (n_worlds, N_CELLS),
    velocities (n_worlds, N_CELLS, 2) and turning rates (n_worlds, N_CELLS), from the joints."""
    q, qd = sim.qpos().reshape(-1, N_CELLS, NQ_CELL), sim.qvel().reshape(-1, N_CELLS, NQ_CELL)
    return q[..., :2], q[..., 2], qd[..., :2], qd[..., 2]


def observe(sim: tiphys.Simulator, goal: np.ndarray, state: tuple | None = None) -> np.ndarray:
    """(n_worlds * N_CELLS, N_INPUTS): every cell's inputs, world-major, for the worlds' goals
    (n_worlds, 2); ``state``: cell_state(sim) where the caller has it already."""
    xy, yaw, v, spin = cell_state(sim) if state is None else state
    c, s = np.cos(yaw), np.sin(yaw)

    def own(d):  # world vectors (n, N_CELLS, 2) in each cell's frame
        return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)

    to_goal = own(goal[:, None, :] - xy)
    dist = np.linalg.norm(to_goal, axis=-1, keepdims=True)
    others = (xy.sum(axis=1, keepdims=True) - xy) / (N_CELLS - 1) - xy
    others = own(others)
    others *= np.minimum(1.0, 1.0 / np.maximum(np.linalg.norm(others, axis=-1, keepdims=True), 1e-9))
    ranges = sim.ranges().reshape(-1, N_CELLS, len(RAY_ANGLES)) / RANGE
    x = np.concatenate([to_goal / np.maximum(dist, 1e-9), np.minimum(dist, 3.0) / 3.0, own(v) / TOP_SPEED,
                        spin[..., None] / TOP_SPIN, others, ranges], axis=-1)
    return x.reshape(-1, N_INPUTS)


def controls(out: np.ndarray) -> np.ndarray:
    """(n_worlds, 2 N_CELLS) thrust controls from the cells' outputs (n_worlds * N_CELLS, 2) in
    [-1, 1]: the pull is TRACTION w|w|, so w = sign(u) sqrt|u| makes it TRACTION u."""
    return (np.sign(out) * np.sqrt(np.abs(out))).reshape(-1, 2 * N_CELLS)


def inside_fence(xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """(...) bool: points (..., 2) within ``margin`` of the fence's footprint."""
    x0, y0, x1, y1 = FENCE
    dx = np.maximum(np.maximum(x0 - xy[..., 0], xy[..., 0] - x1), 0.0)
    dy = np.maximum(np.maximum(y0 - xy[..., 1], xy[..., 1] - y1), 0.0)
    return np.hypot(dx, dy) <= margin
