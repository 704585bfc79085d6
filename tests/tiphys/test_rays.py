"""Range sensors (ModelBuilder.add_rangefinder, Simulator.ranges): the distance along a body's ray
to the first geom of another body or of the world, against geometry worked out independently."""

import numpy as np
import pytest

import tiphys
from tiphys.rotations import euler_quat, quat_to_mat

# the scene's static geoms (on the world body): type, size, position, orientation (degrees xyz)
SCENE = [("sphere", (0.3,), (3.0, 0.0, 1.0), (0, 0, 0)),
         ("box", (0.2, 0.4, 0.3), (0.0, 3.0, 1.0), (0, 0, 45)),
         ("capsule", (0.15, 0.4), (-3.0, 0.0, 1.0), (90, 0, 0)),
         ("cylinder", (0.25, 0.3), (0.0, -3.0, 1.0), (90, 0, 0)),
         ("ellipsoid", (0.2, 0.5, 0.3), (2.0, 2.0, 1.0), (0, 0, 30))]


def _inside(kind, size, p):
    """Whether the geom-frame point p is inside the primitive (an independent test of membership)."""
    x, y, z = p
    if kind == "sphere":
        return x * x + y * y + z * z <= size[0] ** 2
    if kind == "box":
        return abs(x) <= size[0] and abs(y) <= size[1] and abs(z) <= size[2]
    if kind == "capsule":
        zc = np.clip(z, -size[1], size[1])
        return x * x + y * y + (z - zc) ** 2 <= size[0] ** 2
    if kind == "cylinder":
        return x * x + y * y <= size[0] ** 2 and abs(z) <= size[1]
    return (x / size[0]) ** 2 + (y / size[1]) ** 2 + (z / size[2]) ** 2 <= 1.0


def _march(o, d, cutoff):
    """The first point of the ray inside a scene geom or below the ground: 1 mm steps, then bisection."""
    frames = [(k, s, np.array(p), quat_to_mat(euler_quat(np.deg2rad(e)))) for k, s, p, e in SCENE]

    def hit(t):
        q = o + t * d
        return q[2] <= 0.0 or any(_inside(k, s, R.T @ (q - p)) for k, s, p, R in frames)

    ts = np.arange(0.0, cutoff, 1e-3)
    for a, b in zip(ts[:-1], ts[1:]):
        if hit(b):
            for _ in range(30):
                m = 0.5 * (a + b)
                a, b = (a, m) if hit(m) else (m, b)
            return b
    return cutoff


def _scene(rays, n_worlds=1):
    b = tiphys.ModelBuilder(timestep=0.002)
    b.add_ground()
    for k, s, p, e in SCENE:
        b.add_geom(0, k, size=s, pos=p, quat=euler_quat(np.deg2rad(e)))
    body = b.add_body(pos=(0, 0, 1.0))
    b.add_free_joint(body)
    b.add_geom(body, "sphere", size=(0.1,), density=500.0)  # the sensors' own body: never seen
    for pos, axis in rays:
        b.add_rangefinder(body, pos=pos, axis=axis, cutoff=6.0)
    return tiphys.Simulator(b.finalize(), n_worlds)


def test_ranges_to_each_primitive_match_the_analytic_distances():
    """From the centre of a body at 1 m, rays toward each geom give the analytic distance to 1e-5 m:
    the sphere 3 - 0.3, the box turned 45 degrees 3 - 0.2 / cos 45 (its narrower slab is crossed
    first), the capsule lying across the ray 3 - 0.15, the cylinder along the ray 3 - 0.3 (its flat
    end), the ground straight down 1 m, and a ray up at nothing reports its cutoff. The sensors' own
    body (around the origin) is not seen."""
    box_face = 0.2 / np.cos(np.pi / 4)
    rays = [((0, 0, 0), (1, 0, 0)), ((0, 0, 0), (0, 1, 0)), ((0, 0, 0), (-1, 0, 0)), ((0, 0, 0), (0, -1, 0)),
            ((0, 0, 0), (0, 0, -1)), ((0, 0, 0), (0, 0, 1))]
    sim = _scene(rays)
    sim.forward()
    r = sim.ranges()[0]
    np.testing.assert_allclose(r[:5], [3.0 - 0.3, 3.0 - box_face, 3.0 - 0.15, 3.0 - 0.3, 1.0], atol=1e-5)
    assert r[5] == pytest.approx(6.0)


def test_random_rays_agree_with_an_independent_march_through_the_scene():
    """120 rays from random points near the body's centre in random directions: every distance
    equals the first point an independent membership march (1 mm steps, then bisection) finds inside
    a geom or the ground, within 1e-4 m, cutoffs included."""
    rng = np.random.default_rng(3)
    dirs = rng.normal(size=(120, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    dirs[:, 2] = np.abs(dirs[:, 2]) * np.sign(rng.uniform(-0.3, 1.0, 120))  # most go up or level: the scene
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    pos = rng.uniform(-0.05, 0.05, (120, 3))
    sim = _scene([(tuple(p), tuple(d)) for p, d in zip(pos, dirs)])
    sim.forward()
    got = sim.ranges()[0]
    want = [_march(np.array([0, 0, 1.0]) + p, d, 6.0) for p, d in zip(pos, dirs)]
    np.testing.assert_allclose(got, want, atol=1e-4)
    assert (got < 6.0).sum() > 20 and (got == 6.0).sum() > 10  # hits and misses both tested


def test_rays_turn_with_their_body_and_each_world_sees_its_own():
    """Two worlds: one body level, one tilted 30 degrees about x, a ray straight down from each:
    the ground at 1 m and at 1 / cos 30 m."""
    sim = _scene([((0, 0, 0), (0, 0, -1))], n_worlds=2)
    q = sim.qpos()
    q[1, 3:7] = euler_quat(np.deg2rad([30.0, 0, 0]))
    sim.set_qpos(q)
    sim.forward()
    np.testing.assert_allclose(sim.ranges()[:, 0], [1.0, 1.0 / np.cos(np.pi / 6)], rtol=1e-5)


def test_bad_rangefinders_are_refused():
    """A rangefinder on a missing body, along a zero axis or with a non-positive cutoff: ModelError."""
    for bad in (dict(body=5), dict(axis=(0, 0, 0)), dict(cutoff=0.0)):
        b = tiphys.ModelBuilder()
        with pytest.raises(tiphys.ModelError):
            b.add_rangefinder(**{"body": 0, **bad})
