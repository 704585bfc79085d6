"""The helium airship: an envelope (an ellipsoid of helium and skin) with a gondola slung below it,
on one rigid body, and three rotors: two side by side under the envelope pushing along the body's
x (together forward or back, differentially a turn) and one pushing along its z (climb, descend).
It floats in ``tiphys.air``: a little heavier than the air it displaces, so that it sinks slowly
unless the vertical rotor holds it up, and with its centre of mass below its centre of buoyancy,
so that it rights itself.

The controller reads, in the body frame: the goal (clipped to 3 m, over 3), the velocity of the
centre of mass, the yaw rate and the tilt (the world's up in the body frame, x and y); it sets the
three rotors' speeds in [-1, 1] (thrust k w|w|, at most ``THRUST`` or ``LIFT`` N each way).
"""

from __future__ import annotations

import numpy as np

import tiphys

from .frames import body_state, to_body

ENVELOPE = (1.0, 0.4, 0.4)  # semi-axes, m
GONDOLA = (0.15, 0.1, 0.05)  # half sizes, m
GONDOLA_Z = -0.5  # below the envelope's centre
FIN = (0.15, 0.3, 0.005)  # half sizes of the tailplane (the fin is the same, upright), m
AIR = 1.204  # kg/m^3
HEAVY = 1.01  # total mass over the mass of the air the envelope and gondola displace
THRUST = 0.15  # N, each side rotor at full speed (about 1.5 m/s in still air, both together)
LIFT = 0.3  # N, the vertical rotor at full speed (holding altitude takes about 0.08 N)
SIDE = 0.3  # m: the side rotors' offset from the centre line
TIMESTEP = 0.005
CONTROL_DT = 0.05
N_INPUTS, N_OUTPUTS = 9, 3


def build(start_height: float = 2.0) -> tiphys.Model:
    """The airship over flat ground (its body at ``start_height``)."""
    v_env = 4.0 / 3.0 * np.pi * np.prod(ENVELOPE)
    v_gon = 8.0 * np.prod(GONDOLA)
    v_fins = 2 * 8.0 * np.prod(FIN)  # the fins weigh the air they displace; the rest makes up HEAVY
    total = HEAVY * AIR * (v_env + v_gon + v_fins) - AIR * v_fins
    gondola_mass = 0.4 * total  # the payload hangs low: the righting moment
    b = tiphys.ModelBuilder(timestep=TIMESTEP)
    b.add_ground(friction=0.8)
    body = b.add_body(pos=(0, 0, start_height), name="airship")
    b.add_free_joint(body)
    b.add_geom(body, "ellipsoid", size=ENVELOPE, density=(total - gondola_mass) / v_env, name="envelope",
               rgba=(0.85, 0.85, 0.9, 1.0))
    b.add_geom(body, "box", size=GONDOLA, pos=(0, 0, GONDOLA_Z), density=gondola_mass / v_gon, name="gondola",
               rgba=(0.4, 0.3, 0.2, 1.0))
    for name, size in (("fin", (FIN[0], FIN[2], FIN[1])), ("tailplane", FIN)):  # at the tail: it points into the wind
        b.add_geom(body, "box", size=size, pos=(-ENVELOPE[0] - FIN[0] + 0.05, 0, 0), density=AIR, name=name,
                   rgba=(0.6, 0.6, 0.7, 1.0))
    # ctrl in [-1, 1]: thrust k w|w|
    for name, y in (("left", SIDE), ("right", -SIDE)):
        b.add_thrust(body, pos=(0.0, y, GONDOLA_Z), axis=(1, 0, 0), k=THRUST, torque=0.01, ctrlrange=(-1, 1),
                     name=name)
    b.add_thrust(body, pos=(0.0, 0.0, GONDOLA_Z), axis=(0, 0, 1), k=LIFT, torque=0.01, ctrlrange=(-1, 1),
                 name="lift")
    return b.finalize()


def medium() -> tiphys.Water:
    return tiphys.air(top=50.0, density=AIR)


def controls(u: np.ndarray) -> np.ndarray:
    """Network outputs (n, 3) in [-1, 1] are the rotors' speeds (their ctrl) as they are."""
    return np.asarray(u, float)


def observe(sim: tiphys.Simulator, goal: np.ndarray) -> np.ndarray:
    """(n_worlds, N_INPUTS): the controller's inputs for the worlds' goals (n_worlds, 3)."""
    to_goal, R, v = body_state(sim, goal)
    vel = to_body(R, v[:, 3:])
    up = R[:, 2, :]  # the world's z in the body frame
    return np.concatenate([to_goal, vel, v[:, 2:3], up[:, :2]], axis=1)
