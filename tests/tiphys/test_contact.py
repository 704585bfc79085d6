"""Ground contact, Coulomb friction, self-collision."""

import numpy as np
import pytest
import taichi as ti
import trimesh

import tiphys
from tests.tiphys.scenes import box_on_plane
from tiphys.fk import forward_kinematics
from tiphys.kernels.collision import func_detect

nd = ti.types.ndarray()


def _slope_run(mu, angle, seconds):
    m, q0 = box_on_plane(mu, angle)
    sim = tiphys.Simulator(m, 1)
    sim.set_qpos(q0)
    sim.step(round(0.2 / m.timestep))  # settle
    x0, v0 = sim.qpos()[0, :3].copy(), sim.qvel()[0, :3].copy()
    sim.step(round(seconds / m.timestep))
    return x0, v0, sim.qpos()[0, :3], sim.qvel()[0, :3]


def test_box_holds_on_slope_below_angle_of_repose():
    """mu = 0.5 on a 20 degree slope (tan 20 = 0.36 < 0.5): static friction holds the box; it creeps
    less than 1 mm in 2 s."""
    x0, _, x1, v1 = _slope_run(0.5, 20.0, 2.0)
    assert np.linalg.norm(x1 - x0) < 1e-3
    assert np.linalg.norm(v1) < 1e-3


def test_box_slides_with_coulomb_acceleration():
    """mu = 0.2 on a 30 degree slope: the box slides down with a = g (sin 30 - mu cos 30) within 3%."""
    t = 1.0
    _, v0, _, v1 = _slope_run(0.2, 30.0, t)
    a = np.linalg.norm(v1 - v0) / t
    th = np.deg2rad(30.0)
    assert a == pytest.approx(9.81 * (np.sin(th) - 0.2 * np.cos(th)), rel=0.03)
    # and it slides straight down the slope (the plane is tilted about +y, so downhill is +x)
    assert v1[0] > 0 and abs(v1[1]) < 1e-3


def test_resting_box_neither_sinks_nor_jitters():
    """A box placed on the ground sinks less than 1 mm and moves slower than 1 mm/s after 1 s."""
    m, q0 = box_on_plane(1.0, 0.0)
    sim = tiphys.Simulator(m, 1)
    sim.set_qpos(q0)
    sim.step(500)
    q, v = sim.qpos()[0], sim.qvel()[0]
    assert 0.1 - q[2] < 1e-3
    assert np.linalg.norm(v[:3]) < 1e-3 and np.linalg.norm(v[3:]) < 1e-2


def _resting_height(gtype, size, quat=(1, 0, 0, 0), mesh=None):
    b = tiphys.ModelBuilder(timestep=0.002)
    b.add_ground()
    body = b.add_body(pos=(0, 0, 0.5), quat=quat)
    b.add_free_joint(body)
    b.add_geom(body, gtype, size=size, mesh=mesh, density=600)
    sim = tiphys.Simulator(b.finalize(), 1)
    sim.step(1000)
    return sim.qpos()[0, 2], np.linalg.norm(sim.qvel()[0])


@pytest.mark.parametrize("gtype,size,quat,height", [
    ("sphere", (0.1,), (1, 0, 0, 0), 0.1),
    ("capsule", (0.05, 0.2), (np.cos(np.pi / 4), np.sin(np.pi / 4), 0, 0), 0.05),  # lying on its side
    ("cylinder", (0.08, 0.1), (1, 0, 0, 0), 0.1),  # standing on its base
    ("box", (0.1, 0.2, 0.05), (1, 0, 0, 0), 0.05),
    ("ellipsoid", (0.2, 0.1, 0.06), (1, 0, 0, 0), 0.06),
])
def test_every_primitive_rests_on_the_ground(gtype, size, quat, height):
    """Each primitive dropped on the ground comes to rest with its lowest point on the plane (1 mm)."""
    z, speed = _resting_height(gtype, size, quat)
    assert z == pytest.approx(height, abs=1e-3)
    assert speed < 0.01


def test_mesh_rests_on_the_ground():
    """A mesh geom (an icosphere of radius 0.1 m) collides through its convex hull and rests at the
    height of its lowest vertex."""
    mesh = trimesh.creation.icosphere(subdivisions=2, radius=0.1)
    z, speed = _resting_height("mesh", None, mesh=mesh)
    assert z == pytest.approx(-mesh.vertices[:, 2].min(), abs=1.5e-3)
    assert speed < 0.01


def _drop_on_capsule(gtype, size, quat=(1, 0, 0, 0)):
    """A geom dropped from 0.3 m onto a capsule lying along x (radius 0.05) on the ground, in two
    worlds, self-collision on in the first and off in the second: its final height in each."""
    b = tiphys.ModelBuilder(timestep=0.002)
    b.add_ground()
    lower = b.add_body(pos=(0, 0, 0.05))
    b.add_free_joint(lower)
    b.add_geom(lower, "capsule", size=(0.05, 0.3), quat=(np.cos(np.pi / 4), 0, np.sin(np.pi / 4), 0))
    upper = b.add_body(pos=(0, 0, 0.3))
    b.add_free_joint(upper)
    b.add_geom(upper, gtype, size=size, quat=quat)
    sim = tiphys.Simulator(b.finalize(), 2)
    sim.set_world_params(self_collision=[1, 0])
    sim.step(1000)
    return sim.qpos()[:, 9]


def test_capsule_self_collision_stacks():
    """A capsule dropped across another (both free) comes to rest on it: centre distance equals the
    sum of radii within 1 mm; with self-collision switched off in that world it falls through."""
    z = _drop_on_capsule("capsule", (0.04, 0.2), quat=(np.cos(np.pi / 4), np.sin(np.pi / 4), 0, 0))
    assert z[0] == pytest.approx(0.05 + 0.05 + 0.04, abs=1e-3)
    assert z[1] == pytest.approx(0.04, abs=1e-3)


def test_sphere_rests_on_a_capsule():
    """A sphere dropped onto a lying capsule (the sphere-capsule pair) comes to rest on top of it:
    centre height = ground to capsule axis + both radii, within 1 mm; without self-collision it
    falls through to the ground."""
    z = _drop_on_capsule("sphere", (0.04,))
    assert z[0] == pytest.approx(0.05 + 0.05 + 0.04, abs=1e-3)
    assert z[1] == pytest.approx(0.04, abs=1e-3)


def test_friction_scales_per_world():
    """Per-world friction on a 30 degree slope (tan 30 = 0.58): in the same batch the box holds at
    mu = 0.7 and slides at 0.7 * 0.3 = 0.21."""
    m, q0 = box_on_plane(0.7, 30.0)
    sim = tiphys.Simulator(m, 2)
    sim.set_qpos(q0)
    sim.set_world_params(friction=[1.0, 0.3])
    sim.step(500)
    v = np.linalg.norm(sim.qvel()[:, :3], axis=1)
    assert v[0] < 1e-3 and v[1] > 0.5


def test_pgs_tolerance_stops_early_with_the_same_physics():
    """With a tolerance the projected Gauss-Seidel sweeps stop once no row's velocity changes by more
    than it: a box on a 20 degree slope (static friction holds it) and one sliding at mu = 0.2
    take fewer sweeps than without (where they stop only on a sweep that changed nothing, never
    over the cap of 30); the held box still holds within 1 mm in 2 s, at the same place as without
    (1 mm), and the sliding one keeps its Coulomb acceleration (1%)."""
    out = {}
    for tol in (0.0, 1e-5):
        for mu, angle in ((0.5, 20.0), (0.2, 30.0)):
            m, q0 = box_on_plane(mu, angle)
            sim = tiphys.Simulator(m, 1, tolerance=tol)
            sim.set_qpos(q0)
            sim.step(100)
            x0, v0 = sim.qpos()[0, :3].copy(), sim.qvel()[0, :3].copy()
            iters = []
            for _ in range(100):
                sim.step(10)
                iters.append(int(sim.solver_iterations()[0]))
            out[tol, mu] = (x0, v0, sim.qpos()[0, :3], sim.qvel()[0, :3], np.mean(iters))
    for mu in (0.5, 0.2):
        assert out[1e-5, mu][4] < out[0.0, mu][4] <= 30
    x0, _, x1, _, _ = out[1e-5, 0.5]
    assert np.linalg.norm(x1 - x0) < 1e-3
    assert np.linalg.norm(x1 - out[0.0, 0.5][2]) < 1e-3
    a = [np.linalg.norm(out[tol, 0.2][3] - out[tol, 0.2][1]) / 2.0 for tol in (0.0, 1e-5)]
    assert a[1] == pytest.approx(a[0], rel=0.01)


@ti.kernel
def kernel_detect(maxg: ti.template(), margin: float, pair_i: nd, geom_i: nd, geom_f: nd, hull: nd, world_f: nd,
                  xpos: nd, xmat: nd, gxpos: nd, gxmat: nd, con_f: nd, con_i: nd, ncon: nd):
    """Collision detection alone, in every world (func_detect as the step calls it)."""
    for w in range(xpos.shape[0]):
        ncon[w] = func_detect(w, margin, maxg, pair_i, geom_i, geom_f, hull, world_f, xpos, xmat, gxpos, gxmat,
                              con_f, con_i)


def test_broad_phase_beyond_32_geoms(monkeypatch):
    """With more geoms than the smallest thread-local broad-phase table (32; here 41), detection
    finds exactly the overlapping pairs, also among geoms numbered above 32: two free bodies with
    20 spheres each (r = 0.05), sphere i of the second 0.1 - d_i above sphere i of the first and
    0.5 m from every other: 20 contacts, separations -d_i within 1e-6 m, normals +z."""
    b = tiphys.ModelBuilder(timestep=0.002)
    b.add_ground()
    d = 0.001 * (1 + np.arange(20))
    lower, upper = b.add_body(pos=(0, 0, 1)), b.add_body(pos=(0, 0, 1))
    for body in (lower, upper):
        b.add_free_joint(body)
    for i in range(20):
        b.add_geom(lower, "sphere", size=(0.05,), pos=(0.5 * i, 0, 0))
    for i in range(20):
        b.add_geom(upper, "sphere", size=(0.05,), pos=(0.5 * i, 0, 0.1 - d[i]))
    # the bodies' poses come from the numpy kinematics, not from the step kernel (which the
    # Simulator's reset runs): a step kernel with a 64-geom table would be one more compilation of
    # a minute and a half for the suite, on a fresh machine (tests/precompile.py)
    monkeypatch.setattr(tiphys.Simulator, "forward", lambda self: None)
    sim = tiphys.Simulator(b.finalize(), 2)
    assert sim.model.ngeom == 41 and sim._maxg == 64
    xpos, xmat = forward_kinematics(sim.model, sim.qpos()[0])
    m, s = sim.all_arrays()
    s["xpos"].from_numpy(np.tile(xpos, (2, 1, 1)).astype(sim._np_real))
    s["xmat"].from_numpy(np.tile(xmat, (2, 1, 1, 1)).astype(sim._np_real))
    kernel_detect(sim._maxg, sim.options.margin, m["pair_i"], m["geom_i"], m["geom_f"], m["hull"], s["world_f"],
                  s["xpos"], s["xmat"], s["gxpos"], s["gxmat"], s["con_f"], s["con_i"], s["ncon"])
    for c in range(2):
        found = sim.contacts(c)
        assert len(found) == 20
        pairs = {(k["geom1"], k["geom2"]): k for k in found}
        for i in range(20):
            k = pairs[(1 + i, 21 + i)]
            assert k["separation"] == pytest.approx(-d[i], abs=1e-6)
            np.testing.assert_allclose(k["normal"], (0, 0, 1), atol=1e-6)


def test_static_geoms_collide_with_bodies_of_the_world():
    """A ball (r = 0.05) dropped onto a box of the world body (top at 0.2 m) comes to rest on it, at
    0.25 m within 1 mm, as in MuJoCo (0.2496 after 2 s): the world is no parent for the parent-child
    filter. The same on a box of a jointless body welded to the world, in a world with
    self-collision switched off (static geoms are not self-collision). Static geoms never pair with
    each other (the boxes and the ground make no pair)."""
    for welded in (False, True):
        b = tiphys.ModelBuilder(timestep=0.002)
        b.add_ground()
        holder = b.add_body(pos=(0, 0, 0.1)) if welded else 0
        b.add_geom(holder, "box", size=(0.2, 0.2, 0.1), pos=(0, 0, 0) if welded else (0, 0, 0.1))
        ball = b.add_body(pos=(0.05, 0, 0.5))
        b.add_free_joint(ball)
        b.add_geom(ball, "sphere", size=(0.05,))
        m = b.finalize()
        assert m.npair == 2  # the ball with the ground and with the box
        sim = tiphys.Simulator(m, 2)
        sim.set_world_params(self_collision=[1, 0])
        sim.step(1000)
        np.testing.assert_allclose(sim.qpos()[:, 2], 0.25, atol=1e-3)


def test_a_moving_child_collides_with_its_static_parent():
    """A sphere (r = 0.05) on a vertical slide joint, child of a jointless body welded to the world
    that carries a box (top at 0.2 m), falls onto that box and rests at 0.25 m within 1 mm, as in
    MuJoCo (0.2496): a static parent does not filter its children's contacts."""
    b = tiphys.ModelBuilder(timestep=0.002)
    stand = b.add_body(pos=(0, 0, 0.1))
    b.add_geom(stand, "box", size=(0.2, 0.2, 0.1))
    slider = b.add_body(stand, pos=(0, 0, 0.4))
    b.add_slide(slider, axis=(0, 0, 1))
    b.add_geom(slider, "sphere", size=(0.05,))
    sim = tiphys.Simulator(b.finalize(), 1)
    sim.step(1000)
    assert sim.body_pos()[0, slider, 2] == pytest.approx(0.25, abs=1e-3)
