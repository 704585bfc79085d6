"""Cameras: look-at view and perspective projection matrices (numpy), and the three modes."""

from __future__ import annotations

import numpy as np


def look_at(eye, target, up=(0, 0, 1.0)) -> np.ndarray:
    eye, target, up = (np.asarray(a, float) for a in (eye, target, up))
    f = target - eye
    f /= np.linalg.norm(f)
    if abs(f @ up) > 0.999:
        up = np.array([0.0, 1.0, 0.0])
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    M = np.eye(4)
    M[0, :3], M[1, :3], M[2, :3] = s, u, -f
    M[:3, 3] = -M[:3, :3] @ eye
    return M


def perspective(fov_y_deg: float, aspect: float, near: float = 0.05, far: float = 50.0) -> np.ndarray:
    f = 1.0 / np.tan(np.deg2rad(fov_y_deg) / 2)
    P = np.zeros((4, 4))
    P[0, 0], P[1, 1] = f / aspect, f
    P[2, 2], P[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
    P[3, 2] = -1.0
    return P


MODES = ("follow", "fixed", "top", "wide", "close")


def camera_eye_target(mode: str, subject, start) -> tuple:
    """Eye and target for a camera mode: ``follow`` trails the subject from the side and behind,
    ``fixed`` looks at it from a point near the start, ``top`` looks straight down on it; ``wide`` and
    ``close`` are the follow view from four times and half as far."""
    p = np.asarray(subject, float)
    if mode == "follow":
        return p + np.array([-0.9, -1.3, 0.7]), p
    if mode == "fixed":
        s = np.asarray(start, float)
        return s + np.array([-1.5, -2.2, 1.2]), p
    if mode == "top":
        return p + np.array([0.0, -0.01, 3.0]), p
    if mode == "close":  # for creatures of decimetres (the helicopter): the follow view from half as far
        return p + np.array([-0.45, -0.65, 0.35]), p
    if mode == "wide":  # for creatures of metres (the airship): the follow view from four times as far
        return p + np.array([-3.6, -5.2, 2.0]), p
    raise ValueError(f"unknown camera {mode!r}; choose one of {', '.join(MODES)}")
