"""Joint limits, position servos, motors and joint integrity."""

import numpy as np
import pytest

import tiphys


def _arm(kp=50.0, kv=1.0, lo=-30.0, hi=30.0, forcerange=None, damping=0.0):
    b = tiphys.ModelBuilder(timestep=0.002)
    arm = b.add_body(pos=(0, 0, 1.0))
    j = b.add_hinge(arm, axis=(0, 1, 0), range=np.deg2rad([lo, hi]), damping=damping)
    b.add_geom(arm, "capsule", size=(0.03, 0.15), pos=(0.15, 0, 0), quat=(np.cos(np.pi / 4), 0, np.sin(np.pi / 4), 0),
               density=1000)
    b.add_position_actuator(j, kp=kp, kv=kv, forcerange=forcerange)
    return b.finalize()


def test_stiff_motor_pushing_past_limit_stays_within_half_a_degree():
    """A stiff servo commanded to 90 degrees against a 30 degree limit never passes it by more than
    0.5 degree, neither while swinging into it nor while pressing on it for 2 s."""
    m = _arm(kp=500.0, kv=2.0)
    sim = tiphys.Simulator(m, 1)
    sim.set_ctrl([np.deg2rad(90.0)])
    worst = -np.inf
    for _ in range(100):
        sim.step(10)
        worst = max(worst, np.rad2deg(sim.qpos()[0, 0]))
    assert worst < 30.5
    assert worst > 29.5  # it does press on the limit


def test_limits_switch_off_per_world():
    """With joint limits switched off in one world, the same servo reaches its 90 degree target."""
    m = _arm(kp=50.0, kv=1.0)
    sim = tiphys.Simulator(m, 2)
    sim.set_world_params(limits=[1, 0])
    sim.set_ctrl([np.deg2rad(90.0)])
    sim.step(2000)
    q = np.rad2deg(sim.qpos()[:, 0])
    assert q[0] == pytest.approx(30.0, abs=0.5)
    assert q[1] == pytest.approx(90.0, abs=0.5)  # hanging straight down: no gravity sag


def test_widened_limits_scale_the_range_about_its_centre():
    """limits = X scales every range's half-width about its centre: a -30..30 degree hinge pushed to
    90 degrees stops at 30 (X = 1), 60 (X = 2) and 15 (X = 0.5) degrees, all in one batch."""
    m = _arm(kp=500.0, kv=2.0)
    sim = tiphys.Simulator(m, 3)
    sim.set_world_params(limits=[1, 2, 0.5])
    sim.set_ctrl([np.deg2rad(90.0)])
    sim.step(2000)
    np.testing.assert_allclose(np.rad2deg(sim.qpos()[:, 0]), [30.0, 60.0, 15.0], atol=0.5)


def test_position_servo_is_stable_at_stiff_gains():
    """kp = 5000 N m/rad on a 0.4 kg link at 2 ms (natural period 9 ms, far below what explicit Euler
    can integrate at this step): the implicit servo converges to its target without oscillating
    out of control, and its steady-state error matches the static gravity sag m g d / kp."""
    m = _arm(kp=5000.0, kv=5.0, lo=-170, hi=170)
    sim = tiphys.Simulator(m, 1)
    sim.set_ctrl([0.2])
    sim.step(1000)
    q = sim.qpos()[0, 0]
    mass, d = m.body_mass[1], 0.15
    sag = mass * 9.81 * d * np.cos(q) / 5000.0  # gravity pulls the arm down (+y hinge: +q lowers x)
    assert q == pytest.approx(0.2 + sag, abs=1e-4)
    assert abs(sim.qvel()[0, 0]) < 1e-3


def test_force_limit_caps_servo_torque():
    """A servo with forcerange +-0.2 N m cannot hold the horizontal arm (gravity torque m g d = 1.4 N m):
    it reports the clipped force, and the (damped) arm settles where m g d cos q = 0.2."""
    m = _arm(kp=500.0, kv=1.0, lo=-170, hi=170, forcerange=(-0.2, 0.2), damping=0.5)
    sim = tiphys.Simulator(m, 1)
    sim.step(2500)
    assert sim.actuator_force()[0, 0] == pytest.approx(-0.2)
    mgd = m.body_mass[1] * 9.81 * 0.15
    assert sim.qpos()[0, 0] == pytest.approx(np.arccos(0.2 / mgd), abs=np.deg2rad(0.5))


def test_motor_torque_balances_gravity():
    """A torque motor applying exactly m g d holds a horizontal arm still (no limits, no servo)."""
    b = tiphys.ModelBuilder(timestep=0.002)
    arm = b.add_body(pos=(0, 0, 1.0))
    j = b.add_hinge(arm, axis=(0, 1, 0))
    b.add_geom(arm, "sphere", size=(0.05,), pos=(0.3, 0, 0), density=1000)
    b.add_motor(j, gear=2.0)
    m = b.finalize()
    sim = tiphys.Simulator(m, 1)
    sim.set_ctrl([-m.body_mass[1] * 9.81 * 0.3 / 2.0])
    sim.step(500)
    assert abs(sim.qpos()[0, 0]) < 1e-4


def test_chain_joints_do_not_separate_under_vigorous_motion():
    """Joints are exact in generalized coordinates: after 10 s of random servo targets on a free-
    floating 1:50 mass-ratio chain bouncing on the ground, every joint anchor computed from the
    parent and from the child coincides within 1 mm."""
    rng = np.random.default_rng(1)
    b = tiphys.ModelBuilder(timestep=0.002)
    b.add_ground()
    root = b.add_body(pos=(0, 0, 0.5))
    b.add_free_joint(root)
    b.add_geom(root, "box", size=(0.15, 0.1, 0.05), density=1000)
    parent, anchors = root, []
    for k in range(3):
        child = b.add_body(parent, pos=(0.15 if k == 0 else 0.12, 0, 0))
        for axis in ((0, 0, 1), (0, 1, 0)):
            j = b.add_hinge(child, axis=axis, range=(-1.5, 1.5))
            b.add_position_actuator(j, kp=20.0, kv=0.5)
        b.add_geom(child, "capsule", size=(0.015 - 0.004 * k, 0.05), pos=(0.06, 0, 0),
                   quat=(np.cos(np.pi / 4), 0, np.sin(np.pi / 4), 0), density=1000)
        anchors.append((parent, child, np.array([0.15 if k == 0 else 0.12, 0, 0])))
        parent = child
    m = b.finalize()
    assert m.body_mass[1] / m.body_mass[-1] > 50
    sim = tiphys.Simulator(m, 1)
    for _ in range(50):
        sim.set_ctrl(rng.uniform(-1.5, 1.5, m.nu))
        sim.step(100)
    assert not sim.failed()[0]
    pos, R = sim.body_pos()[0], sim.body_xmat()[0]
    for p, c, off in anchors:
        assert np.linalg.norm(pos[p] + R[p] @ off - pos[c]) < 1e-3
