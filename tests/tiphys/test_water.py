"""Water: exact hydrostatics on triangle meshes, the drag law, and what they make happen."""

import numpy as np
import pytest

import tiphys
from tiphys.rotations import euler_quat, quat_to_mat


def _body(gtype, size, density, pos=(0, 0, 0), quat=(1, 0, 0, 0), gravity=(0, 0, -9.81), mesh=None):
    b = tiphys.ModelBuilder(timestep=0.002, gravity=gravity)
    body = b.add_body(pos=pos, quat=quat)
    b.add_free_joint(body)
    b.add_geom(body, gtype, size=size, density=density, mesh=mesh)
    return b.finalize()


def _tilt_deg(sim):
    R = sim.body_xmat()[0, 1]
    return np.rad2deg(np.arccos(np.clip(abs(R[2, 2]), 0, 1)))


@pytest.mark.parametrize("gtype,size", [("sphere", (0.1,)), ("box", (0.1, 0.1, 0.1))])
@pytest.mark.parametrize("density", [250.0, 500.0, 970.0])
def test_floats_with_submerged_fraction_equal_to_density_ratio(gtype, size, density):
    """Spheres (an 80-triangle icosphere) and 12-triangle cubes of density 250, 500, 970 come to rest
    with submerged volume fraction equal to density / 1000 within 1%. (A linear damping term, the
    documented option standing in for wave radiation, lets them settle within the 10 s.)"""
    m = _body(gtype, size, density, quat=euler_quat(np.deg2rad([3, 2, 0])))
    sim = tiphys.Simulator(m, 1, water=tiphys.Water(linear=50.0))
    sim.step(5000)
    assert np.linalg.norm(sim.qvel()[0, :3]) < 5e-3  # at rest in heave (a sphere may still spin)
    assert sim.submerged_fraction()[0, 1] == pytest.approx(density / 1000.0, rel=0.01)


def test_unstable_cube_turns_and_stable_cube_does_not():
    """A cube of density 500 (inside 0.21..0.79 of water's) placed face-up with a 1 degree tilt turns
    away from face-up; one of density 970 stays face-up."""
    tilts = {}
    for density in (500.0, 970.0):
        m = _body("box", (0.1, 0.1, 0.1), density, pos=(0, 0, 0.1 - 0.2 * density / 1000.0),
                  quat=euler_quat(np.deg2rad([1.0, 0, 0])))
        sim = tiphys.Simulator(m, 1, water=tiphys.Water(linear=50.0))
        sim.step(3000)
        tilts[density] = _tilt_deg(sim)
    assert tilts[500.0] > 20.0
    assert tilts[970.0] < 2.0


def test_tall_box_tips_over_and_floats_on_its_side():
    """A box four times taller than wide, placed upright at density 500, ends lying on its side."""
    m = _body("box", (0.05, 0.05, 0.2), 500.0, pos=(0, 0, 0.0), quat=euler_quat(np.deg2rad([0.5, 0, 0])))
    sim = tiphys.Simulator(m, 1, water=tiphys.Water(linear=50.0))
    sim.step(5000)
    R = sim.body_xmat()[0, 1]
    assert abs(R[2, 2]) < 0.1  # the long (local z) axis is horizontal
    assert sim.submerged_fraction()[0, 1] == pytest.approx(0.5, rel=0.01)


@pytest.mark.parametrize("density", [2000.0, 500.0])
def test_fully_submerged_body_starts_with_reduced_gravity(density):
    """At rest under water a body accelerates at g (1 - rho_w / rho_b): down when denser, up when lighter."""
    m = _body("sphere", (0.05,), density, pos=(0, 0, -1.0))
    sim = tiphys.Simulator(m, 1, water=tiphys.Water())
    sim.step(1)
    a = sim.qvel()[0, 2] / m.timestep
    assert a == pytest.approx(-9.81 * (1 - 1000.0 / density), rel=1e-3)


def _heave(drag: bool):
    m = _body("box", (0.2, 0.2, 0.05), 500.0, pos=(0, 0, 0.03))
    sim = tiphys.Simulator(m, 1, water=tiphys.Water(drag=drag, air=False))
    z = []
    for _ in range(2000):
        sim.step(5)
        z.append(sim.qpos()[0, 2])
    return np.array(z), sim


def test_buoyancy_is_conservative_and_drag_dissipates():
    """A flat float released 3 cm above its equilibrium heaves: with drag off its oscillation keeps its
    amplitude (buoyancy is conservative; peaks within 1% over 20 s); with quadratic drag on, the
    amplitude dies away (below a tenth of its start in the last 2 s of 20)."""
    z, _ = _heave(drag=False)
    peaks = [z[i] for i in range(1, len(z) - 1) if z[i] >= z[i - 1] and z[i] > z[i + 1]]
    assert len(peaks) > 10
    assert np.ptp(peaks) < 0.01 * 0.03
    z, _ = _heave(drag=True)
    assert np.max(np.abs(z[-200:])) < 0.1 * 0.03


def _drag_law(tri, v, rho, cd, cf):
    """The documented law summed over triangles (an independent numpy implementation)."""
    x0, x1, x2 = tri[:, 0:3], tri[:, 3:6], tri[:, 6:9]
    an = 0.5 * np.cross(x1 - x0, x2 - x0)
    A = np.linalg.norm(an, axis=1)
    n = an / A[:, None]
    vn = n @ v
    F = -(0.5 * rho * cd * A * np.where(vn > 0, vn, 0) ** 2)[:, None] * n
    vt = v[None, :] - vn[:, None] * n
    F -= (0.5 * rho * cf * A * np.linalg.norm(vt, axis=1))[:, None] * vt
    return F.sum(axis=0)


def test_terminal_speed_of_sinking_sphere_matches_drag_law():
    """A sphere of density 1500 sinks at the speed where the documented law's drag equals its weight
    minus buoyancy, within 3%."""
    water = tiphys.Water(resolution=2)
    m = _body("sphere", (0.05,), 1500.0, pos=(0, 0, -0.3))
    sim = tiphys.Simulator(m, 1, water=water)
    sim.step(1000)
    v_sim = -sim.qvel()[0, 2]
    from tiphys.water import surface_triangles
    tri = surface_triangles(m, 2)[0]
    net = (m.body_mass[1] - 1000.0 * sim.body_volume[1]) * 9.81
    lo, hi = 0.0, 10.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _drag_law(tri, np.array([0, 0, -mid]), 1000.0, water.cd, water.cf)[2] < net:
            lo = mid
        else:
            hi = mid
    assert v_sim == pytest.approx(lo, rel=0.03)
    # and the law itself behaves as documented: about cd/2 for a sphere (Newtonian flow)
    cd_eff = net / (0.5 * 1000.0 * np.pi * 0.05**2 * lo**2)
    assert 0.45 < cd_eff < 0.6


def test_flat_plate_drag_broadside_and_edgewise():
    """A thin plate moved at 1 m/s broadside and edgewise feels the law's force: pressure drag on the
    facing faces plus skin friction on the faces along the flow (1e-3 relative)."""
    a, b_, c = 0.2, 0.2, 0.005
    m = _body("box", (a, b_, c), 1000.0, pos=(0, 0, -1.0), gravity=(0, 0, 0))
    water = tiphys.Water(air=False)
    out = []
    for v in ([0, 0, -1.0], [-1.0, 0, 0]):
        sim = tiphys.Simulator(m, 1, water=water)
        sim.set_qvel(v + [0, 0, 0])
        sim.step(1)
        out.append(sim.fluid_force()[0, 1, :3])
    q = 0.5 * 1000.0
    # broadside: pressure on the big face in front, skin friction on the four edge faces
    broadside = q * (water.cd * 4 * a * b_ + water.cf * (2 * 4 * a * c + 2 * 4 * b_ * c))
    # edgewise: pressure on one edge face, skin friction on the two big faces and two edge faces
    edgewise = q * (water.cd * 4 * b_ * c + water.cf * (2 * 4 * a * b_ + 2 * 4 * a * c))
    assert out[0][2] == pytest.approx(broadside, rel=1e-3)
    assert out[1][0] == pytest.approx(edgewise, rel=1e-3)
    assert out[0][2] / out[1][0] > 20


def _submerged_reference(corners, level=0.0):
    """Volume and centroid of the part of a convex polytope (its corner points) below z = level:
    the convex hull of the corners below and the edge crossings, split into tetrahedra."""
    from scipy.spatial import ConvexHull

    pts = [p for p in corners if p[2] <= level]
    for i in range(len(corners)):
        for j in range(i + 1, len(corners)):
            a, b = corners[i], corners[j]
            if (a[2] - level) * (b[2] - level) < 0:
                pts.append(a + (level - a[2]) / (b[2] - a[2]) * (b - a))
    pts = np.array(pts)
    hull = ConvexHull(pts)
    inside = pts.mean(axis=0)
    vol, mom = 0.0, np.zeros(3)
    for f in hull.simplices:
        tet = np.vstack([pts[f], inside])
        v = abs(np.linalg.det(tet[:3] - tet[3])) / 6.0
        vol += v
        mom += v * tet.mean(axis=0)
    return vol, mom / vol


@pytest.mark.parametrize("angles", [(0, 0, 0), (30, 20, 10), (45, 60, 0)])
def test_buoyancy_is_exact_for_a_coarse_box_in_any_orientation(angles):
    """For a 12-triangle box in any orientation and depth, the net pressure force equals rho g V_sub to
    1e-4 relative and acts through the centre of buoyancy (torque about the COM = (c_b - c_m) x F)."""
    q = euler_quat(np.deg2rad(angles))
    m = _body("box", (0.1, 0.15, 0.2), 500.0, pos=(0, 0, 0), quat=q, gravity=(0, 0, -9.81))
    R = quat_to_mat(q)
    for z in (-0.05, 0.0, 0.08):
        sim = tiphys.Simulator(m, 1, water=tiphys.Water(drag=False, air=False), max_speed=1e9)
        qpos = sim.qpos()
        qpos[0, 2] = z
        sim.set_qpos(qpos)
        sim.step(1)
        corners = np.array([[x, y, w] for x in (-0.1, 0.1) for y in (-0.15, 0.15) for w in (-0.2, 0.2)])
        V, cb = _submerged_reference(corners @ R.T + np.array([0, 0, z]))
        F = sim.fluid_force()[0, 1]
        assert F[2] == pytest.approx(1000 * 9.81 * V, rel=1e-4)
        assert np.linalg.norm(F[:2]) < 1e-4 * F[2]
        torque = np.cross(cb - np.array([0, 0, z]), F[:3])
        np.testing.assert_allclose(F[3:], torque, atol=1e-4 * F[2] * 0.2)
        assert sim.submerged_fraction()[0, 1] == pytest.approx(V / 0.024, rel=1e-4, abs=1e-6)


def test_force_is_continuous_across_the_surface():
    """Lowering a tilted box through the surface in 1 mm steps, the buoyancy never jumps: each change
    is bounded by rho g (largest horizontal section) dz, and it is 0 above and rho g V below."""
    q = euler_quat(np.deg2rad([20, 35, 0]))
    m = _body("box", (0.05, 0.05, 0.05), 500.0, quat=q, gravity=(0, 0, -9.81))
    sim = tiphys.Simulator(m, 1, water=tiphys.Water(drag=False, air=False), max_speed=1e9)
    Fz = []
    for z in np.arange(0.12, -0.12, -0.001):
        qpos = sim.qpos()
        qpos[0, :3] = (0, 0, z)
        qpos[0, 3:] = q
        sim.set_qpos(qpos)
        sim.set_qvel(np.zeros(6))
        sim.step(1)
        Fz.append(sim.fluid_force()[0, 1, 2])
    Fz = np.array(Fz)
    assert Fz[0] == 0.0 and Fz[-1] == pytest.approx(1000 * 9.81 * 0.001, rel=1e-4)
    max_section = 0.1 * 0.1 * np.sqrt(3)  # a cube's largest cross-section is below sqrt(3) faces
    assert np.max(np.abs(np.diff(Fz))) < 1000 * 9.81 * max_section * 0.001


def _paddler(power_s, recovery_s):
    """A floating box with a hinged plate below its stern, driven by a servo through a sawtooth."""
    b = tiphys.ModelBuilder(timestep=0.002)
    hull = b.add_body(pos=(0, 0, 0))
    b.add_free_joint(hull)
    b.add_geom(hull, "box", size=(0.2, 0.1, 0.05), density=400)
    plate = b.add_body(hull, pos=(-0.2, 0, -0.05))
    j = b.add_hinge(plate, axis=(0, 1, 0), range=(-1.2, 1.2))
    b.add_geom(plate, "box", size=(0.005, 0.08, 0.08), pos=(0, 0, -0.08), density=1000)
    b.add_position_actuator(j, kp=30.0, kv=0.5)
    sim = tiphys.Simulator(b.finalize(), 1, water=tiphys.Water())
    period = power_s + recovery_s
    t = 0.0
    while t < 6 * period:
        ph = t % period
        # +theta swings the plate's lower edge towards -x: the power stroke sweeps -0.6 -> +0.6
        if ph < power_s:
            target = -0.6 + 1.2 * ph / power_s
        else:
            target = 0.6 - 1.2 * (ph - power_s) / recovery_s
        sim.set_ctrl([target])
        sim.step(5)
        t += 5 * 0.002
    return sim.qpos()[0, 0]


def test_fast_power_stroke_slow_recovery_gives_net_thrust():
    """Quadratic drag makes a fast backward sweep push harder than a slow forward one: the float moves
    forward (+x); with the timing reversed it moves backward: the principle of the dog's paddling."""
    forward = _paddler(0.1, 0.4)
    backward = _paddler(0.4, 0.1)
    assert forward > 0.05
    assert backward < -0.05
