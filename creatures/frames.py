"""What the flying creatures sense, in their body frame: the pose and velocity of their one body
and the goal seen from it."""

from __future__ import annotations

import numpy as np

import tiphys


def body_state(sim: tiphys.Simulator, goal: np.ndarray, clip: float = 3.0) -> tuple:
    """For body 1 of every world: (to_goal, R, v): the goal (n_worlds, 3) in the body frame, clipped
    to ``clip`` m and over ``clip``; the body's rotation (n_worlds, 3, 3); its velocity (n_worlds, 6),
    world angular then linear (Simulator.body_velocity)."""
    p = sim.body_pos()[:, 1]
    R = sim.body_xmat()[:, 1]
    v = sim.body_velocity()[:, 1]
    to_goal = to_body(R, goal - p)
    dist = np.linalg.norm(to_goal, axis=1, keepdims=True)
    to_goal = to_goal * np.minimum(1.0, clip / np.maximum(dist, 1e-9)) / clip
    return to_goal, R, v


def to_body(R: np.ndarray, x: np.ndarray) -> np.ndarray:
    """World vectors (n, 3) in the body frames R (n, 3, 3): R^T x."""
    return np.einsum("nji,nj->ni", R, x)
