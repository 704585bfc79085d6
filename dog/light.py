"""The light: a point at a fixed position or moving along a path, per world, as a function of time.

Each world's light is one row of ``light_f`` (LIGHT_N floats): kind, then parameters.
  fixed:     (x, y, z)
  line:      start (x, y, z), velocity (vx, vy) m/s
  circle:    centre (x, y, z), radius, angular speed (rad/s), start angle
  waypoints: up to 4 points (x, y) visited at a constant speed, z fixed (then it stops)
Positions are world coordinates (m); ``dog.tasks`` places lights relative to the dog's start.
"""

from __future__ import annotations

import numpy as np

FIXED, LINE, CIRCLE, WAYPOINTS = 0, 1, 2, 3
LIGHT_N = 12


def fixed(x, y, z=0.3):
    r = np.zeros(LIGHT_N)
    r[0], r[1:4] = FIXED, (x, y, z)
    return r


def line(x, y, vx, vy, z=0.3):
    r = np.zeros(LIGHT_N)
    r[0], r[1:4], r[4:6] = LINE, (x, y, z), (vx, vy)
    return r


def circle(cx, cy, radius, omega, phase=0.0, z=0.3):
    r = np.zeros(LIGHT_N)
    r[0], r[1:4], r[4:7] = CIRCLE, (cx, cy, z), (radius, omega, phase)
    return r


def waypoints(points, speed, z=0.3):
    pts = np.asarray(points, float).reshape(-1, 2)
    if not 1 <= len(pts) <= 4:
        raise ValueError("waypoints: between 1 and 4 points")
    pts = np.concatenate([pts, np.repeat(pts[-1:], 4 - len(pts), axis=0)])
    r = np.zeros(LIGHT_N)
    r[0], r[1], r[2], r[3:11] = WAYPOINTS, z, speed, pts.ravel()
    return r


def position(row, t) -> np.ndarray:
    """Reference (numpy) position of a light row at time t; the kernels implement the same."""
    kind = int(row[0])
    if kind == FIXED:
        return row[1:4].copy()
    if kind == LINE:
        return np.array([row[1] + row[4] * t, row[2] + row[5] * t, row[3]])
    if kind == CIRCLE:
        a = row[6] + row[5] * t
        return np.array([row[1] + row[4] * np.cos(a), row[2] + row[4] * np.sin(a), row[3]])
    pts = row[3:11].reshape(4, 2)
    s = row[2] * t
    for k in range(3):
        seg = np.linalg.norm(pts[k + 1] - pts[k])
        if s <= seg and seg > 0:
            p = pts[k] + (pts[k + 1] - pts[k]) * s / seg
            return np.array([p[0], p[1], row[1]])
        s -= seg
    return np.array([pts[3, 0], pts[3, 1], row[1]])
