"""Thrust actuators (a rotor's force along a body axis and its reaction torque) and velocity
servos (a wheel's motor), against analytic results."""

import numpy as np
import pytest

import tiphys
from tiphys.rotations import euler_quat


def _box(mass=1.0, half=(0.1, 0.2, 0.05), gravity=(0, 0, -9.81), thrusts=(), quat=(1, 0, 0, 0)):
    """A free box of ``mass`` at 1 m with the given thrusts (dicts of add_thrust's arguments)."""
    b = tiphys.ModelBuilder(timestep=0.002, gravity=gravity)
    body = b.add_body(pos=(0, 0, 1.0), quat=quat)
    b.add_free_joint(body)
    vol = 8 * np.prod(half)
    b.add_geom(body, "box", size=half, density=mass / vol)
    for t in thrusts:
        b.add_thrust(body, **t)
    return b.finalize()


def test_thrust_equal_to_weight_hovers_and_more_climbs_at_the_excess():
    """A 1 kg box with a rotor of k = 1e-3 N s^2 along its z at its centre: at w = sqrt(m g / k) it
    hovers (height within 1e-5 m of its start after 1 s), at 1.1 w it climbs with a = 0.21 g
    (z - z0 = a t (t + h) / 2, symplectic Euler's exact sum over the steps, within 1e-4 after 1 s),
    a w of the opposite sign pushes down (thrust k w|w|), and the actuator's force readout is the
    thrust."""
    m = _box(thrusts=[dict(k=1e-3)])
    g = 9.81
    w0 = np.sqrt(1.0 * g / 1e-3)
    sim = tiphys.Simulator(m, 3)
    sim.set_ctrl([[w0], [1.1 * w0], [-w0]])
    sim.step(500)
    z = sim.body_pos()[:, 1, 2]
    assert abs(z[0] - 1.0) < 1e-5
    climb = 0.5 * 1.0 * (1.0 + 0.002)  # t (t + h) / 2
    assert z[1] - 1.0 == pytest.approx(0.21 * g * climb, rel=1e-4)
    assert z[2] - 1.0 == pytest.approx(-2 * g * climb, rel=1e-4)  # thrust and gravity both down
    np.testing.assert_allclose(sim.actuator_force()[:, 0], [g, 1.21 * g, -g], rtol=1e-5)


def test_thrust_turns_with_the_body():
    """The thrust is along the body's axis, not the world's: the box tilted 30 degrees about x and
    held in zero gravity accelerates along its own z, (0, -sin 30, cos 30) a, at a = F / m (the
    displacement a t (t + h) / 2 within 1e-6 m after 0.5 s)."""
    q = euler_quat(np.deg2rad([30.0, 0.0, 0.0]))
    m = _box(gravity=(0, 0, 0), thrusts=[dict(k=1.0)], quat=q)
    sim = tiphys.Simulator(m, 1)
    sim.set_ctrl([[2.0]])  # 4 N on 1 kg
    sim.step(250)  # 0.5 s
    d = sim.body_pos()[0, 1] - np.array([0, 0, 1.0])
    want = 0.5 * 4.0 * 0.5 * 0.502 * np.array([0.0, -np.sin(np.pi / 6), np.cos(np.pi / 6)])
    np.testing.assert_allclose(d, want, atol=1e-6)


def test_reaction_torque_spins_the_body_at_ratio_times_thrust_over_inertia():
    """In zero gravity, a rotor through the centre with a reaction-torque ratio of 0.02 m and 5 N of
    thrust turns the box about its z the other way, at alpha = -0.02 * 5 / Izz: the spin rate after
    0.5 s within 0.2% of alpha t (a principal axis: no gyroscopic coupling)."""
    half = np.array([0.1, 0.2, 0.05])
    m = _box(gravity=(0, 0, 0), half=half, thrusts=[dict(k=5.0, torque=0.02)])
    izz = 1.0 * ((2 * half[0]) ** 2 + (2 * half[1]) ** 2) / 12
    sim = tiphys.Simulator(m, 1)
    sim.set_ctrl([[1.0]])
    sim.step(250)
    wz = sim.qvel()[0, 5]
    assert wz == pytest.approx(-0.02 * 5.0 / izz * 0.5, rel=2e-3)


def test_off_centre_thrust_gives_the_lever_arm_torque():
    """A rotor 0.1 m along the box's x, pushing along z, in zero gravity: the box's angular
    acceleration about y is -0.1 F / Iyy and its centre accelerates at F / m at first (spin rate
    and climb over 0.1 s within 1% of the analytic ones)."""
    half = np.array([0.1, 0.2, 0.05])
    m = _box(gravity=(0, 0, 0), half=half, thrusts=[dict(k=2.0, pos=(0.1, 0.0, 0.0))])
    iyy = 1.0 * ((2 * half[0]) ** 2 + (2 * half[2]) ** 2) / 12
    sim = tiphys.Simulator(m, 1)
    sim.set_ctrl([[1.0]])  # 2 N
    sim.step(50)  # 0.1 s: the tilt stays under 10 degrees
    assert sim.qvel()[0, 4] == pytest.approx(-0.1 * 2.0 / iyy * 0.1, rel=1e-2)
    assert sim.qvel()[0, 2] == pytest.approx(2.0 * 0.1, rel=1e-2)


def test_ranges_clip_the_speed_and_the_thrust():
    """ctrlrange clips the rotor speed before squaring, forcerange the thrust after."""
    m = _box(thrusts=[dict(k=1.0, ctrlrange=(-2.0, 2.0)), dict(k=1.0, forcerange=(0.0, 3.0))])
    sim = tiphys.Simulator(m, 1)
    sim.set_ctrl([[5.0, 5.0]])
    sim.step(1)
    np.testing.assert_allclose(sim.actuator_force()[0], [4.0, 3.0], rtol=1e-6)


def test_bad_thrusts_are_refused_and_not_exported():
    """A thrust on the world, along a zero axis or with a negative k is refused with a ModelError;
    a model with a thrust is not written as MJCF (MuJoCo has no quadratic rotor)."""
    for bad in (dict(body=0), dict(axis=(0, 0, 0)), dict(k=-1.0)):
        b = tiphys.ModelBuilder()
        body = b.add_body(pos=(0, 0, 1))
        b.add_free_joint(body)
        b.add_geom(body, "sphere", size=(0.1,))
        with pytest.raises(tiphys.ModelError):
            b.add_thrust(**{"body": body, **bad})
    from tiphys.mjcf_export import save_mjcf

    with pytest.raises(ValueError, match="thrust"):
        save_mjcf(_box(thrusts=[dict(k=1.0)]), "/nonexistent")


def test_velocity_servo_spins_a_wheel_up_to_its_command_as_implicit_euler_says():
    """A wheel (a cylinder on a hinge about its axis, in zero gravity) driven by a velocity servo of
    kv = 0.05 N m s/rad: its speed after n steps is c (1 - (I / (I + h kv))^n), the implicit
    (backward Euler) response of I wdot = kv (c - w), within 1e-5 relative; with a force range of
    0.01 N m the servo gives the clipped torque, and the wheel spins up at 0.01 / I."""
    b = tiphys.ModelBuilder(timestep=0.002, gravity=(0, 0, 0))
    wheels = []
    for k in range(2):
        body = b.add_body(pos=(k, 0, 0.5))
        j = b.add_hinge(body, axis=(0, 0, 1))
        b.add_geom(body, "cylinder", size=(0.1, 0.02), density=1000.0)
        wheels.append(j)
    b.add_velocity_actuator(wheels[0], kv=0.05)
    b.add_velocity_actuator(wheels[1], kv=0.05, forcerange=(-0.01, 0.01))
    m = b.finalize()
    mass = 1000.0 * np.pi * 0.1 ** 2 * 0.04
    inertia = 0.5 * mass * 0.1 ** 2
    sim = tiphys.Simulator(m, 1)
    sim.set_ctrl([[10.0, 10.0]])
    sim.step(200)
    w = sim.qvel()[0]
    want = 10.0 * (1 - (inertia / (inertia + 0.002 * 0.05)) ** 200)
    assert w[0] == pytest.approx(want, rel=1e-5)
    assert w[1] == pytest.approx(0.01 / inertia * 0.4, rel=1e-5)
    assert abs(sim.actuator_force()[0, 1]) == pytest.approx(0.01, rel=1e-6)
