"""Smooth dynamics against exact solutions, conservation laws and MuJoCo."""

import numpy as np
import pytest

import tiphys
from tests.tiphys.scenes import CHAIN_XML, kinetic_potential


def _free_box(pos=(0, 0, 1.0), size=(0.1, 0.2, 0.3), ground=False):
    b = tiphys.ModelBuilder(timestep=0.002)
    if ground:
        b.add_ground()
    body = b.add_body(pos=pos)
    b.add_free_joint(body)
    b.add_geom(body, "box", size=size, density=500)
    return b.finalize()


def test_free_fall_matches_exact_solution():
    """A free body under gravity: velocity is exactly g t; position is the exact parabola up to the
    first-order term of semi-implicit Euler (z_n = z0 + v0 t - g t^2/2 - g h t/2)."""
    m = _free_box()
    sim = tiphys.Simulator(m, 1)
    sim.set_qvel([0.3, 0, 2.0, 0, 0, 0])
    n, h, g = 400, m.timestep, 9.81
    sim.step(n)
    t = n * h
    q, v = sim.qpos()[0], sim.qvel()[0]
    assert v[2] == pytest.approx(2.0 - g * t, abs=1e-4)
    assert v[0] == pytest.approx(0.3, abs=1e-6)
    assert q[2] == pytest.approx(1.0 + 2.0 * t - 0.5 * g * t * t - 0.5 * g * h * t, abs=1e-4)
    assert q[0] == pytest.approx(0.3 * t, abs=1e-5)
    assert abs(q[2] - (1.0 + 2.0 * t - 0.5 * g * t * t)) <= 0.5 * g * h * t + 1e-4


def test_torque_free_tumbling_conserves_angular_momentum():
    """An asymmetric body spinning near its intermediate axis tumbles (Dzhanibekov), while its
    world-frame angular momentum stays constant within 1% over 3 s (24 rad of spin)."""
    m = tiphys.ModelBuilder(timestep=0.001, gravity=(0, 0, 0))
    body = m.add_body(pos=(0, 0, 0))
    m.add_free_joint(body)
    m.add_geom(body, "box", size=(0.05, 0.15, 0.3), density=1000)
    model = m.finalize()
    sim = tiphys.Simulator(model, 1)
    sim.set_qvel([0, 0, 0, 0.01, 8.0, 0.01])

    def momentum():
        v = sim.body_velocity()[0, 1]
        R = sim.body_xmat()[0, 1]
        I = R @ model.body_inertia[1] @ R.T
        return I @ v[:3], 0.5 * v[:3] @ I @ v[:3]

    L0, E0 = momentum()
    omega_body0 = sim.qvel()[0, 3:].copy()
    sim.step(3000)
    L1, E1 = momentum()
    assert np.linalg.norm(L1 - L0) < 0.01 * np.linalg.norm(L0)
    # it really tumbled: the body-frame spin axis has moved away from its start
    assert np.linalg.norm(sim.qvel()[0, 3:] - omega_body0) > 1.0


def test_free_tumbling_against_mujoco():
    """A tumbling free body under gravity (1 ms steps, 1 s) against MuJoCo RK4 at 0.1 ms: the linear
    velocity is exact and the angular velocity is at least as close as MuJoCo's own Euler
    integrator at the same 1 ms timestep gets."""
    mujoco = pytest.importorskip("mujoco")
    xml = """<mujoco><option timestep="0.001" gravity="0 0 -9.81"/><worldbody><body pos="0 0 0"><freejoint/>
        <geom type="box" size="0.05 0.15 0.3" density="1000"/></body></worldbody></mujoco>"""
    v0 = [0.5, 0, 1.0, 0.01, 8.0, 0.01]

    def mj(integrator, dt):
        mm = mujoco.MjModel.from_xml_string(xml)
        mm.opt.integrator, mm.opt.timestep = integrator, dt
        md = mujoco.MjData(mm)
        md.qvel[:] = v0
        for _ in range(round(1.0 / dt)):
            mujoco.mj_step(mm, md)
        return md.qvel.copy()

    ref = mj(mujoco.mjtIntegrator.mjINT_RK4, 1e-4)
    euler = mj(mujoco.mjtIntegrator.mjINT_EULER, 1e-3)
    sim = tiphys.Simulator(tiphys.load_mjcf(xml), 1)
    sim.set_qvel(v0)
    sim.step(1000)
    v = sim.qvel()[0]
    np.testing.assert_allclose(v[:3], ref[:3], atol=1e-3)
    assert np.linalg.norm(v[3:] - ref[3:]) <= 1.05 * np.linalg.norm(euler[3:] - ref[3:])


def _pendulum(length=1.0, r=0.02, timestep=0.002):
    b = tiphys.ModelBuilder(timestep=timestep)
    arm = b.add_body(pos=(0, 0, 2.0))
    b.add_hinge(arm, axis=(0, 1, 0))
    b.add_geom(arm, "sphere", size=(r,), pos=(0, 0, -length), density=7800)
    return b.finalize()


def test_pendulum_small_angle_period():
    """Small-angle period of a physical pendulum equals 2 pi sqrt(I_pivot / (m g d)) within 0.5%."""
    m = _pendulum()
    sim = tiphys.Simulator(m, 1)
    sim.set_qpos([np.deg2rad(2.0)])
    mass, d = m.body_mass[1], 1.0
    I_pivot = m.body_inertia[1][0, 0] + mass * d * d
    T_exact = 2 * np.pi * np.sqrt(I_pivot / (mass * 9.81 * d))
    angles = []
    for _ in range(int(3 * T_exact / m.timestep)):
        sim.step()
        angles.append(sim.qpos()[0, 0])
    a = np.array(angles)
    t = (np.arange(len(a)) + 1) * m.timestep
    # downward zero crossings, linearly interpolated
    idx = np.where((a[:-1] > 0) & (a[1:] <= 0))[0]
    tc = t[idx] + (t[idx + 1] - t[idx]) * a[idx] / (a[idx] - a[idx + 1])
    T = np.mean(np.diff(tc))
    assert T == pytest.approx(T_exact, rel=0.005)


def _double_pendulum():
    b = tiphys.ModelBuilder(timestep=0.002)
    l1 = b.add_body(pos=(0, 0, 2.0))
    b.add_hinge(l1, axis=(0, 1, 0))
    b.add_geom(l1, "capsule", size=(0.03, 0.25), pos=(0, 0, -0.25), density=1000)
    l2 = b.add_body(l1, pos=(0, 0, -0.5))
    b.add_hinge(l2, axis=(0, 1, 0))
    b.add_geom(l2, "capsule", size=(0.03, 0.25), pos=(0, 0, -0.25), density=1000)
    return b.finalize()


def test_double_pendulum_energy_drift():
    """An undamped double pendulum (chaotic, large swings) keeps its total energy within 1% of the
    energy it started with over 10 s at the default 2 ms timestep."""
    m = _double_pendulum()
    sim = tiphys.Simulator(m, 1)
    sim.set_qpos([np.deg2rad(100), np.deg2rad(-40)])
    ke, pe = kinetic_potential(sim)
    E0 = ke + pe
    lowest = pe - (m.body_mass[1:] * 9.81 * 2.0).sum()  # energy scale: relative to hanging still
    scale = E0 - lowest
    errs = []
    for _ in range(50):
        sim.step(100)
        ke, pe = kinetic_potential(sim)
        errs.append(ke + pe - E0)
    assert np.max(np.abs(errs)) < 0.01 * scale


def test_default_sweeps_reach_the_symplectic_fixed_point():
    """The default number of fixed-point sweeps solves the implicit step (1) to within 3% of how far
    the explicit treatment (one sweep) stays from it: after 0.5 s of the chaotic double pendulum
    the state differs from the 8-sweep solution by 1% of the one-sweep difference (measured)."""
    m = _double_pendulum()

    def state(sweeps):
        sim = tiphys.Simulator(m, 1) if sweeps is None else tiphys.Simulator(m, 1, sweeps=sweeps)
        sim.set_qpos([np.deg2rad(100), np.deg2rad(-40)])
        sim.step(250)
        return np.concatenate([sim.qpos()[0], sim.qvel()[0]])

    converged = state(8)
    explicit = np.abs(state(1) - converged).max()
    assert explicit > 0.05  # the sweeps matter here at all
    assert np.abs(state(None) - converged).max() < 0.03 * explicit


def _chain_pair(xml, q0=(0.3, -0.5, 0.8)):
    """The chain ``xml`` in tiphys (its own 0.5 ms steps) and in MuJoCo (RK4 at 0.1 ms), both at q0:
    (mujoco, MjModel, MjData, Simulator)."""
    mujoco = pytest.importorskip("mujoco")
    mm = mujoco.MjModel.from_xml_string(xml)
    mm.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    mm.opt.timestep = 1e-4
    md = mujoco.MjData(mm)
    md.qpos[:] = q0
    mujoco.mj_forward(mm, md)
    sim = tiphys.Simulator(tiphys.load_mjcf(xml), 1)
    sim.set_qpos(np.array(q0))
    return mujoco, mm, md, sim


def _worst_angle_deg(mujoco, mm, md, sim):
    """The largest joint-angle difference (degrees) over the first 0.5 s, compared every 10 ms."""
    worst = 0.0
    for _ in range(50):
        sim.step(20)
        for _ in range(100):
            mujoco.mj_step(mm, md)
        worst = max(worst, np.max(np.abs(sim.qpos()[0] - md.qpos)))
    return np.rad2deg(worst)


def test_hinge_chain_matches_mujoco_rk4():
    """A three-link hinge chain (one skewed axis) loaded from one MJCF file (0.5 ms steps) in tiphys
    and in MuJoCo (RK4, 0.1 ms) gives the same joint angles within 1 degree over the first 0.5 s."""
    mujoco, mm, md, sim = _chain_pair(CHAIN_XML)
    np.testing.assert_allclose(sim.model.body_mass, mm.body_mass, rtol=1e-9)
    assert _worst_angle_deg(mujoco, mm, md, sim) < 1.0


OFFSET_CHAIN_XML = (CHAIN_XML
                    .replace('<joint name="j1" type="hinge" axis="0 1 0"/>',
                             '<joint name="j1" type="hinge" pos="0.1 0 0.05" axis="0 1 0"/>')
                    .replace('<joint name="j3" type="hinge" axis="0 0.6 0.8"/>',
                             '<joint name="j3" type="hinge" pos="0.05 0.02 0" axis="0 0.6 0.8"/>'))


def test_hinges_off_the_body_origin_match_mujoco():
    """The chain with two hinges placed away from their bodies' origins (the body turns about the
    joint's anchor, not its origin) gives MuJoCo's body positions at the start (within 1e-5 m)
    and its joint angles within 1 degree over 0.5 s."""
    assert OFFSET_CHAIN_XML.count('pos="0.1 0 0.05"') == 1 and OFFSET_CHAIN_XML.count('pos="0.05 0.02 0"') == 1
    mujoco, mm, md, sim = _chain_pair(OFFSET_CHAIN_XML)
    np.testing.assert_allclose(sim.body_pos()[0], md.xpos, atol=1e-5)
    assert _worst_angle_deg(mujoco, mm, md, sim) < 1.0
