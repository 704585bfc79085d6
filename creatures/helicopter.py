"""The helicopter: a four-rotor one (a quadcopter). A flat box body with four arms in a cross, a
rotor at the end of each pushing along the body's z: front and back spin one way, left and right
the other, so that their reaction torques cancel when all four turn alike and a difference between
the pairs turns it about its vertical axis; a difference across the body tilts it, and the tilted
thrust moves it. It flies in ``tiphys.air`` (the fluid law's drag on its faces) and rests on the
ground on its body.

The controller reads, in the body frame: the goal (clipped to 3 m, over 3), the velocity of the
centre of mass (over 2 m/s), the angular velocity (over 5 rad/s) and the world's up (3); it sets
the four rotors' speeds: a network output u in [-1, 1] is the speed w = (u + 1) / 2 of full, and
the thrust THRUST w^2. Hovering takes w = sqrt(m g / (4 THRUST)), about 0.7.
"""

from __future__ import annotations

import numpy as np

import tiphys

from .frames import body_state, to_body

BODY = (0.08, 0.08, 0.03)  # half sizes, m
ARM = 0.2  # m: the rotors' distance from the centre
ARM_SIZE = (0.1, 0.01, 0.01)  # half sizes of each arm, m
MASS = 1.0  # kg, body and arms
THRUST = 5.0  # N, one rotor at full speed: the four lift twice the weight
DRAG_TORQUE = 0.02  # m: the rotors' reaction torque per newton of thrust
AIR = 1.204  # kg/m^3
TIMESTEP = 0.005
CONTROL_DT = 0.02
N_INPUTS, N_OUTPUTS = 12, 4
# (x, y) of the rotors in the body frame and their spin: +1 reacts clockwise seen from above
ROTORS = (("front", (ARM, 0.0), 1.0), ("left", (0.0, ARM), -1.0), ("back", (-ARM, 0.0), 1.0),
          ("right", (0.0, -ARM), -1.0))


def build() -> tiphys.Model:
    """The helicopter over flat ground, resting on it."""
    b = tiphys.ModelBuilder(timestep=TIMESTEP)
    b.add_ground(friction=0.8)
    body = b.add_body(pos=(0, 0, start_height()), name="helicopter")
    b.add_free_joint(body)
    density = MASS / volume()
    b.add_geom(body, "box", size=BODY, density=density, name="body", rgba=(0.2, 0.3, 0.6, 1.0))
    for name, (x, y), _ in ROTORS:
        yaw = np.arctan2(y, x)
        b.add_geom(body, "box", size=ARM_SIZE, pos=(0.5 * x, 0.5 * y, 0.0),
                   quat=(np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)), density=density, name=f"arm_{name}",
                   rgba=(0.3, 0.3, 0.3, 1.0))
    for name, (x, y), spin in ROTORS:
        b.add_thrust(body, pos=(x, y, BODY[2]), axis=(0, 0, 1), k=THRUST, torque=spin * DRAG_TORQUE,
                     ctrlrange=(0, 1), name=name)
    return b.finalize()


def start_height() -> float:
    """The body's height resting on the ground (m)."""
    return BODY[2] + 0.0005


def medium() -> tiphys.Water:
    return tiphys.air(top=50.0, density=AIR)


def volume() -> float:
    """The air it displaces (m^3): its body and arms."""
    return float(8.0 * np.prod(BODY) + 4 * 8.0 * np.prod(ARM_SIZE))


def hover_speed(model: tiphys.Model) -> float:
    """The rotor speed (of full) at which the four hold the helicopter's weight less the air's buoyancy."""
    return float(np.sqrt((model.body_mass[1] - AIR * volume()) * 9.81 / (4 * THRUST)))


def controls(u: np.ndarray) -> np.ndarray:
    """Network outputs (n, 4) in [-1, 1] -> the rotors' speeds in [0, 1] of full (their ctrl)."""
    return 0.5 * (np.asarray(u, float) + 1.0)


def observe(sim: tiphys.Simulator, goal: np.ndarray) -> np.ndarray:
    """(n_worlds, N_INPUTS): the controller's inputs for the worlds' goals (n_worlds, 3)."""
    to_goal, R, v = body_state(sim, goal)
    vel = to_body(R, v[:, 3:]) / 2.0
    spin = to_body(R, v[:, :3]) / 5.0
    up = R[:, 2, :]  # the world's z in the body frame
    return np.concatenate([to_goal, vel, spin, up], axis=1)
