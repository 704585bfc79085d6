"""The four-rotor helicopter (creatures/helicopter.py) and its task: its physics as designed (hover,
the yaw and tilt torques of its rotors, each against the rigid-body result), its sensors, its
outputs and its drawn starts."""

import numpy as np
import pytest

import tiphys
from creatures import helicopter as H
from creatures.tasks import get_task
from tiphys.rotations import euler_quat


def _sim(n=1, height=2.0):
    m = H.build()
    sim = tiphys.Simulator(m, n, water=H.medium())
    q = sim.qpos()
    q[:, 2] = height
    sim.set_qpos(q)
    sim.forward()
    return m, sim


def test_it_hovers_at_the_speed_that_holds_its_weight_less_the_airs_buoyancy():
    """Its mass is MASS; at hover_speed (from its weight less the weight of the air it displaces)
    all four rotors hold it within 1 mm over 2 s, level; 5% faster it climbs at about
    (4 THRUST w^2 - (m - rho V) g) / m (within 5% over 0.5 s: drag is small at these speeds)."""
    m, sim = _sim(2)
    w = H.hover_speed(m)
    assert m.body_mass[1] == pytest.approx(H.MASS, rel=1e-9) and 0.6 < w < 0.8
    sim.set_ctrl([[w] * 4, [1.05 * w] * 4])
    sim.step(100)
    z = sim.body_pos()[:, 1, 2]
    a = (4 * H.THRUST * (1.05 * w) ** 2 - (H.MASS - H.AIR * H.volume()) * 9.81) / H.MASS
    assert z[1] - 2.0 == pytest.approx(0.5 * a * 0.5 * 0.505, rel=0.05)  # a t (t + h) / 2
    sim.step(300)
    assert abs(sim.body_pos()[0, 1, 2] - 2.0) < 1e-3
    assert sim.body_xmat()[0, 1, 2, 2] > 1 - 1e-9


def test_a_pair_faster_than_the_other_turns_it_and_a_side_faster_tilts_it():
    """Front and back faster than left and right by the same lift in all: it turns about its
    vertical axis at DRAG_TORQUE (T_lr - T_fb) / I_zz (within 2% over 0.2 s: clockwise from above
    for the front-back pair), without tilting; the front faster than the back: it pitches nose-up at
    ARM (T_f - T_b) / I_yy (within 2%)."""
    m, sim = _sim(2)
    w, d = H.hover_speed(m), 0.05
    sim.set_ctrl([[w + d, w - d, w + d, w - d], [w + d, w, w - d, w]])
    sim.step(40)
    spin = sim.body_velocity()[:, 1, :3]
    t_hi, t_lo = H.THRUST * (w + d) ** 2, H.THRUST * (w - d) ** 2
    inertia = np.diag(m.body_inertia[1])
    assert spin[0, 2] == pytest.approx(2 * H.DRAG_TORQUE * (t_lo - t_hi) / inertia[2] * 0.2, rel=0.02)
    assert spin[0, 2] < 0 and np.abs(spin[0, :2]).max() < 1e-6
    assert spin[1, 1] == pytest.approx(-H.ARM * (t_hi - t_lo) / inertia[1] * 0.2, rel=0.02)  # nose up: -y


def test_sensors_give_the_goal_velocity_spin_and_up_in_the_body_frame_and_outputs_map_to_speeds():
    """Facing +y, a light 2 m along world +x reads (0, -2, 0) / 3 in the body frame and a far one is
    clipped to 3 m; at rest the velocity and spin inputs are zero and the up input is (0, 0, 1);
    outputs -1, 0, 1 are rotor speeds 0, 1/2 and full."""
    m, sim = _sim(2)
    q = sim.qpos()
    q[:, 3:7] = euler_quat(np.deg2rad([0, 0, 90.0]))
    sim.set_qpos(q)
    sim.forward()
    x = H.observe(sim, np.array([[2.0, 0.0, 2.0], [0.0, 30.0, 2.0]]))
    assert x.shape == (2, H.N_INPUTS)
    np.testing.assert_allclose(x[0, :3], [0.0, -2.0 / 3.0, 0.0], atol=1e-6)
    assert np.linalg.norm(x[1, :3]) == pytest.approx(1.0)
    np.testing.assert_allclose(x[:, 3:9], 0.0, atol=1e-9)
    np.testing.assert_allclose(x[:, 9:], [[0, 0, 1]] * 2, atol=1e-9)
    np.testing.assert_allclose(H.controls(np.array([[-1.0, 0.0, 1.0, 0.5]])), [[0.0, 0.5, 1.0, 0.75]])


def test_starts_rest_on_the_ground_and_lights_are_in_range():
    """500 drawn starts rest on the ground (their height the body's half height, and settled there
    with the rotors off); the lights lie 1.5-4 m away horizontally and 1-3 m up; the same seed and
    stream give the same starts."""
    task = get_task("helicopter-to-light")
    s = task.draw(500, 0, "train", generation=2)
    assert np.all(s.z0 == H.start_height())
    r = np.linalg.norm(s.goal[:, :2], axis=1)
    assert r.min() >= 1.5 and r.max() <= 4.0 and s.goal[:, 2].min() >= 1.0 and s.goal[:, 2].max() <= 3.0
    np.testing.assert_array_equal(task.draw(500, 0, "train", generation=2).goal, s.goal)
    m, sim = _sim(1, H.start_height())
    sim.step(100)
    assert abs(sim.body_pos()[0, 1, 2] - H.BODY[2]) < 2e-3
