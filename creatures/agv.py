"""The automated guided vehicle: a box chassis on two driven wheels (cylinders on hinges, each with
a velocity servo) and a ball caster (a sphere on a ball joint, free to roll), in a square room with
a pillar in the middle (static walls, geoms of the world). Seven range sensors at the front of the
chassis look from 90 degrees left to 90 degrees right.

The controller reads, in the chassis frame: the direction to the goal (a unit vector) and its
distance (clipped to 3 m, over 3), the forward and sideways speed over the start's speed limit,
the yaw rate, the limit itself (over MAX_SPEED) and the seven ranges (over RANGE); it sets the two
wheels' rim speeds in [-1, 1] times the limit (``wheel_speeds``): it chooses how fast to go, and
the limit governs the scale, as a robot's speed governor does.

Touching a wall is judged geometrically: the chassis' footprint (the wheels and the caster lie
inside it) against the walls' footprints, with a margin (``touching``). The walls are taller than
the chassis, so the footprints decide it.
"""

from __future__ import annotations

import numpy as np

import tiphys

CHASSIS = (0.2, 0.15, 0.04)  # half sizes, m
CHASSIS_MASS = 4.0  # kg
# m: the drive wheels' radius and half width (thin: the two rims of a wheel scrub little in a turn)
WHEEL_R, WHEEL_HALF = 0.06, 0.005
WHEEL_X, WHEEL_Y = 0.05, 0.12  # the axle's place under the chassis
CASTER_R, CASTER_X = 0.03, -0.15
RIDE = WHEEL_R  # the axle's height above the ground, where the chassis' centre sits
ROOM = 2.5  # the room spans [-ROOM, ROOM] in x and y, inside its walls
PILLAR = 0.5  # the pillar's half size, at the centre
WALL_T, WALL_H = 0.05, 0.15  # half thickness and half height of the walls
WHEEL_SPEED = 10.0  # rad/s at full control: 0.6 m/s
KV = 0.3  # N m per rad/s: the wheels' velocity servos
TORQUE = 0.4  # N m, each wheel at most: 6.7 N at the rim, below the 15 N of traction a drive wheel has
RANGE = 2.0  # m: the range sensors' cutoff
RAY_ANGLES = np.deg2rad([-90, -60, -30, 0, 30, 60, 90])
RAY_Z = 0.075  # the rays' height over the axle: above the wheels, on the chassis' top, below the walls' top
MAX_SPEED = 0.6  # m/s: the largest speed limit a start draws
TIMESTEP = 0.01  # turning rates within 4% of those at 1 ms
CONTROL_DT = 0.05
N_INPUTS, N_OUTPUTS = 7 + len(RAY_ANGLES), 2


def _walls() -> np.ndarray:
    r, t = ROOM, WALL_T
    return np.array([[-r - 2 * t, -r - 2 * t, r + 2 * t, -r], [-r - 2 * t, r, r + 2 * t, r + 2 * t],
                     [-r - 2 * t, -r, -r, r], [r, -r, r + 2 * t, r], [-PILLAR, -PILLAR, PILLAR, PILLAR]])


# (n_walls, 4): every wall's footprint as (x_min, y_min, x_max, y_max), m: the room's four and the pillar
WALLS = _walls()
# (n_walls, 4, 2): their corners, for the separating-axis test
WALL_CORNERS = np.stack([WALLS[:, [0, 1]], WALLS[:, [2, 1]], WALLS[:, [2, 3]], WALLS[:, [0, 3]]], axis=1)


def build() -> tiphys.Model:
    """The AGV at the origin's height, in its room (place it with its free joint's qpos)."""
    b = tiphys.ModelBuilder(timestep=TIMESTEP)
    # collision classes: the ground (1) touches everything; the walls (2) the chassis only; the wheels
    # and the caster nothing but the ground (they lie inside the chassis' footprint)
    b.add_ground(friction=0.9)
    for k, (x0, y0, x1, y1) in enumerate(WALLS):
        b.add_geom(0, "box", size=((x1 - x0) / 2, (y1 - y0) / 2, WALL_H), pos=((x0 + x1) / 2, (y0 + y1) / 2, WALL_H),
                   contype=2, conaffinity=2, name=f"wall{k}", rgba=(0.55, 0.5, 0.45, 1.0))
    chassis = b.add_body(pos=(0, 0, RIDE), name="chassis")
    b.add_free_joint(chassis)
    b.add_geom(chassis, "box", size=CHASSIS, pos=(0, 0, 0.03), mass=CHASSIS_MASS, friction=0.3, contype=2,
               conaffinity=3, name="chassis",
               rgba=(0.9, 0.6, 0.1, 1.0))
    axle = (np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0)  # the cylinder's z onto the body's y
    for name, y in (("left", WHEEL_Y), ("right", -WHEEL_Y)):
        w = b.add_body(chassis, pos=(WHEEL_X, y, 0.0), name=f"{name}_wheel")
        j = b.add_hinge(w, axis=(0, 1, 0), name=f"{name}_axle")
        b.add_geom(w, "cylinder", size=(WHEEL_R, WHEEL_HALF), quat=axle, mass=0.3, friction=0.9,
                   conaffinity=0, name=f"{name}_wheel", rgba=(0.15, 0.15, 0.15, 1.0))
        b.add_velocity_actuator(j, kv=KV, ctrlrange=(-WHEEL_SPEED, WHEEL_SPEED), forcerange=(-TORQUE, TORQUE),
                                name=name)
    caster = b.add_body(chassis, pos=(CASTER_X, 0.0, CASTER_R - RIDE), name="caster")
    b.add_ball(caster, name="caster")
    b.add_geom(caster, "sphere", size=(CASTER_R,), mass=0.05, friction=0.9, conaffinity=0, name="caster",
               rgba=(0.7, 0.7, 0.7, 1))
    for k, a in enumerate(RAY_ANGLES):
        b.add_rangefinder(chassis, pos=(CHASSIS[0] * np.cos(a), CHASSIS[1] * np.sin(a), RAY_Z),
                          axis=(np.cos(a), np.sin(a), 0.0), cutoff=RANGE, name=f"range{k}")
    return b.finalize()


def footprint(pos: np.ndarray, R: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """(n, 4, 2): the chassis' footprint corners in the world's xy for chassis positions (n, 3)
    and rotations (n, 3, 3), grown by ``margin``."""
    hx, hy = CHASSIS[0] + margin, CHASSIS[1] + margin
    local = np.array([[hx, hy, 0], [-hx, hy, 0], [-hx, -hy, 0], [hx, -hy, 0]])
    return (pos[:, None, :] + np.einsum("nij,kj->nki", R, local))[..., :2]


def touching(pos: np.ndarray, R: np.ndarray, margin: float = 0.01) -> np.ndarray:
    """(n,) bool: the chassis' footprint, grown by ``margin``, overlaps a wall's: separating axes in
    the plane, the walls' x and y and the chassis' two axes."""
    corners = footprint(pos, R, margin)  # (n, 4, 2)
    W, wc = WALLS, WALL_CORNERS
    hit = np.ones((len(pos), len(W)), bool)
    for ax in (0, 1):  # the walls' axes
        lo, hi = corners[..., ax].min(1)[:, None], corners[..., ax].max(1)[:, None]
        hit &= (lo < W[None, :, 2 + ax]) & (hi > W[None, :, ax])
    for ax in (0, 1):  # the chassis' axes
        u = R[:, :2, ax]
        u = u / np.linalg.norm(u, axis=1, keepdims=True)
        pc = np.einsum("nkd,nd->nk", corners, u)
        pw = np.einsum("mkd,nd->nmk", wc, u)
        hit &= (pc.min(1)[:, None] < pw.max(2)) & (pc.max(1)[:, None] > pw.min(2))
    return hit.any(axis=1)


def observe(sim: tiphys.Simulator, goal: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """(n_worlds, N_INPUTS): the controller's inputs for the worlds' goals (n_worlds, 2) and speed
    limits (n_worlds,)."""
    p = sim.body_pos()[:, 1]
    R = sim.body_xmat()[:, 1]
    v = sim.body_velocity()[:, 1]
    to_goal = np.einsum("nji,nj->ni", R[:, :2, :2], goal - p[:, :2])
    dist = np.linalg.norm(to_goal, axis=1, keepdims=True)
    vel = np.einsum("nji,nj->ni", R, v[:, 3:])[:, :2] / limit[:, None]
    return np.concatenate([to_goal / np.maximum(dist, 1e-9), np.minimum(dist, 3.0) / 3.0, vel, v[:, 2:3],
                           (limit / MAX_SPEED)[:, None], sim.ranges() / RANGE], axis=1)


def wheel_speeds(out: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """(n, 2) wheel speeds (rad/s) from the controller's outputs (n, 2) in [-1, 1]: rim speeds of
    ``out`` times the worlds' speed limits (n,), m/s."""
    return np.clip(out * (limit / WHEEL_R)[:, None], -WHEEL_SPEED, WHEEL_SPEED)
