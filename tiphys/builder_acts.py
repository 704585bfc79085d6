"""The builder's actuators and sensors (mixed into tiphys.ModelBuilder): servos and motors on
joints, rotors' thrust on bodies, range sensors."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .assembly import ModelError
from .layout import ACT_MOTOR, ACT_POSITION, ACT_THRUST, ACT_VELOCITY, JNT_HINGE, JNT_SLIDE


@dataclass
class _Actuator:
    name: str
    type: int
    joint: int
    gear: float
    kp: float
    kv: float
    ctrlrange: tuple | None
    forcerange: tuple | None
    body: int = -1  # a thrust's body, site, unit axis (body frame) and reaction-torque ratio
    site: tuple = (0.0, 0.0, 0.0)
    axis: tuple = (0.0, 0.0, 0.0)
    torque: float = 0.0


class ActuatorsAndSensors:
    """add_position_actuator, add_motor, add_velocity_actuator, add_thrust, add_rangefinder; the
    builder keeps ``_acts``, ``_rays``, ``_joints`` and ``_bodies``."""

    # ---- actuators ----------------------------------------------------------------------
    def add_position_actuator(self, joint: int, kp: float, kv: float = 0.0, ctrlrange=None,
                              forcerange=None, gear: float = 1.0, name: str | None = None) -> int:
        """PD servo: force = kp (ctrl - gear q) - kv gear qdot, clipped to ``forcerange``."""
        return self._add_act(ACT_POSITION, joint, gear, kp, kv, ctrlrange, forcerange, name)

    def add_motor(self, joint: int, gear: float = 1.0, ctrlrange=None, forcerange=None,
                  name: str | None = None) -> int:
        """Torque (or force) motor: joint force = gear * ctrl."""
        return self._add_act(ACT_MOTOR, joint, gear, 0.0, 0.0, ctrlrange, forcerange, name)

    def add_velocity_actuator(self, joint: int, kv: float, ctrlrange=None, forcerange=None, gear: float = 1.0,
                              name: str | None = None) -> int:
        """Velocity servo (a wheel's motor): force = kv (ctrl - gear qdot), clipped to ``forcerange``;
        MuJoCo's ``velocity`` actuator. Implicit in the step, as a position servo's damping."""
        return self._add_act(ACT_VELOCITY, joint, gear, 0.0, kv, ctrlrange, forcerange, name)

    def add_thrust(self, body: int, pos=(0, 0, 0), axis=(0, 0, 1), k: float = 1.0, torque: float = 0.0,
                   ctrlrange=None, forcerange=None, name: str | None = None) -> int:
        """A rotor on ``body``: ctrl is its speed w (rad/s, signed) and it pushes the body with the
        thrust k w|w| (N) along ``axis`` (body frame) at the point ``pos`` (body frame), clipped to
        ``forcerange``, and with the reaction torque -torque * thrust about the axis (``torque``: the
        drag-to-thrust ratio of the rotor, m; positive for a rotor spinning about +axis for w > 0).
        The thrust turns with the body (it is a body force, in no joint)."""
        if not 0 < body < len(self._bodies):
            raise ModelError(f"thrust: body {body} does not exist or is the world")
        a = np.asarray(axis, float)
        if a.shape != (3,) or not np.isfinite(a).all() or np.linalg.norm(a) == 0:
            raise ModelError(f"thrust {name!r}: axis must be a nonzero 3-vector, got {axis}")
        if not (np.isfinite(k) and k >= 0 and np.isfinite(torque)):
            raise ModelError(f"thrust {name!r}: k must be finite and non-negative, torque finite")
        u = self._check_act(None, 0.0, 0.0, ctrlrange, forcerange, name)
        self._acts.append(_Actuator(u, ACT_THRUST, -1, float(k), 0.0, 0.0, *self._ranges(ctrlrange, forcerange),
                                    body=int(body), site=tuple(map(float, pos)),
                                    axis=tuple(a / np.linalg.norm(a)), torque=float(torque)))
        return len(self._acts) - 1

    @staticmethod
    def _ranges(ctrlrange, forcerange):
        return (None if ctrlrange is None else tuple(map(float, ctrlrange)),
                None if forcerange is None else tuple(map(float, forcerange)))

    def _check_act(self, joint, kp, kv, ctrlrange, forcerange, name) -> str:
        """The actuator's name once its joint (None: none), gains and ranges are checked."""
        if joint is not None:
            if not 0 <= joint < len(self._joints):
                raise ModelError(f"actuator: joint {joint} does not exist")
            if self._joints[joint].type not in (JNT_HINGE, JNT_SLIDE):
                raise ModelError(f"actuator on joint {self._joints[joint].name!r}: only hinge and slide "
                                 "joints can be actuated")
        for label, r in (("ctrlrange", ctrlrange), ("forcerange", forcerange)):
            if r is not None and not float(r[0]) <= float(r[1]):
                raise ModelError(f"actuator {name!r}: {label} lower bound above upper: {r}")
        if kp < 0 or kv < 0:
            raise ModelError(f"actuator {name!r}: kp and kv must be non-negative")
        return name or f"actuator{len(self._acts)}"

    def _add_act(self, kind, joint, gear, kp, kv, ctrlrange, forcerange, name):
        name = self._check_act(joint, kp, kv, ctrlrange, forcerange, name)
        self._acts.append(_Actuator(name, kind, joint, float(gear), float(kp), float(kv),
                                    *self._ranges(ctrlrange, forcerange)))
        return len(self._acts) - 1

    # ---- sensors --------------------------------------------------------------------------
    def add_rangefinder(self, body: int, pos=(0, 0, 0), axis=(1, 0, 0), cutoff: float = 10.0,
                        name: str | None = None) -> int:
        """A range sensor on ``body`` (0: fixed in the world): the distance from ``pos`` along
        ``axis`` (body frame) to the first geom of another body or of the world, ``cutoff`` (m) if
        none is nearer (``Simulator.ranges``)."""
        if not 0 <= body < len(self._bodies):
            raise ModelError(f"rangefinder: body {body} does not exist")
        a = np.asarray(axis, float)
        if a.shape != (3,) or not np.isfinite(a).all() or np.linalg.norm(a) == 0:
            raise ModelError(f"rangefinder {name!r}: axis must be a nonzero 3-vector, got {axis}")
        if not (np.isfinite(cutoff) and cutoff > 0):
            raise ModelError(f"rangefinder {name!r}: cutoff must be positive, got {cutoff}")
        self._rays.append((name or f"ray{len(self._rays)}", int(body), tuple(map(float, pos)),
                           tuple(a / np.linalg.norm(a)), float(cutoff)))
        return len(self._rays) - 1
