"""The fluid stage against an independent float64 implementation of the law, triangle by triangle."""

import numpy as np
import pytest

import tiphys
from tests.tiphys.scenes import QUADRUPED, fluid_drag, random_quadruped_state
from tiphys.water import (
    BFL_AN,
    BFL_CENTER,
    BFL_HALF,
    TRI_AREA,
    TRI_AREA_MOMENT,
    TRI_CENTROID,
    TRI_CHUNK,
    TRI_NORMAL,
    TRI_NXQ,
    TRI_RADIUS,
    chunk_bodies,
    fluid_rows,
    surface_triangles,
    triangle_rows,
)


def _pressure(x, d, wet, rho_g):
    """One sub-triangle in the world frame: buoyancy force and moment about the origin, submerged-
    volume integral, area and centroid (the law of tiphys/water.py, written out)."""
    an = 0.5 * np.cross(x[1] - x[0], x[2] - x[0])
    A = np.linalg.norm(an)
    z = np.zeros(3)
    if A <= 1e-14:
        return z, z, 0.0, 0.0, x.mean(axis=0)
    n = an / A
    Fb, Mb, vol = z, z, 0.0
    if wet:
        Fb = -rho_g * A * d.sum() / 3.0 * n
        px = A / 12.0 * (d @ x + d.sum() * x.sum(axis=0))
        Mb = -rho_g * np.cross(px, n)
        vol = -A * d.sum() / 3.0 * n[2]
    return Fb, Mb, vol, A, x.mean(axis=0)


def _capped(F, T, vrel, om, m, Ic, h):
    fn = np.linalg.norm(F)
    if fn > 1e-12 and h * fn > m * abs(vrel @ (F / fn)):
        F = F * m * abs(vrel @ (F / fn)) / (h * fn)
    tn = np.linalg.norm(T)
    if tn > 1e-12:
        e = T / tn
        lim = abs(om @ e) * (e @ Ic @ e)
        if h * tn > lim:
            T = T * lim / (h * tn)
    return F, T


def _reference(model, water, pos, xmat, com, vel, h):
    """(nbody, 6) force and torque about each centre of mass, (nbody,) submerged volume, for one
    world's body poses and velocities: every triangle moved to the world and clipped at the surface."""
    tri, _, body_tri, _ = surface_triangles(model, water.resolution)
    rho_g, u = water.density * 9.81, np.asarray(water.current, float)
    out, vols, kinds = np.zeros((model.nbody, 6)), np.zeros(model.nbody), np.zeros(3, int)
    for b in range(1, model.nbody):
        R, o, cm = xmat[b], pos[b], com[b]
        om, vcm = vel[b, :3], vel[b, 3:]
        v0 = vcm - np.cross(om, cm)  # velocity of the point at the world origin
        sums = {k: np.zeros(3) for k in ("Fb", "Mb", "Fw", "Mw", "Fa", "Ma")}
        sums["vol"] = 0.0
        water_args = (om, v0, u, water.density, water.cd, water.cf, water.linear)
        air_args = (om, v0, np.zeros(3), water.air_density, water.cd, water.cf, 0.0)
        for t in range(body_tri[b, 0], body_tri[b, 0] + body_tri[b, 1]):
            x = tri[t].reshape(3, 3) @ R.T + o
            d = water.level - x[:, 2]
            wet = d > 0
            kinds[int(wet.sum() == 3) if wet.all() or not wet.any() else 2] += 1  # dry, wet, cut
            pieces = []  # (vertices, depths clipped at 0, wet)
            if wet.all() or not wet.any():
                pieces.append((x, np.where(wet, d, 0.0), bool(wet.all())))
            else:
                lone = wet if wet.sum() == 1 else ~wet
                i0 = int(np.flatnonzero(lone)[0])
                a, bb, c = i0, (i0 + 1) % 3, (i0 + 2) % 3
                pab = x[a] + d[a] / (d[a] - d[bb]) * (x[bb] - x[a])
                pac = x[a] + d[a] / (d[a] - d[c]) * (x[c] - x[a])
                dp = np.maximum(d, 0.0)
                pieces.append((np.array([x[a], pab, pac]), np.array([dp[a], 0, 0]), bool(wet[a])))
                pieces.append((np.array([pab, x[bb], x[c]]), np.array([0, dp[bb], dp[c]]), not wet[a]))
                pieces.append((np.array([pab, x[c], pac]), np.array([0, dp[c], 0]), not wet[a]))
            # pressure on each piece; drag on the triangle's part in each fluid, at that part's
            # centroid (a cut triangle's quad is the two pieces after the first)
            parts = {True: [0.0, np.zeros(3)], False: [0.0, np.zeros(3)]}  # wet: [area, area * centroid]
            for xs, ds, w in pieces:
                Fb, Mb, vol, A, xc = _pressure(xs, ds, w, rho_g)
                sums["Fb"] += Fb
                sums["Mb"] += Mb
                sums["vol"] += vol
                parts[w][0] += A
                parts[w][1] = parts[w][1] + A * xc
            an = np.cross(x[1] - x[0], x[2] - x[0])
            for w, (A, Ac) in parts.items():
                if A > 1e-14:
                    F, M = fluid_drag(A, an / np.linalg.norm(an), Ac / A, *(water_args if w else air_args))
                    sums["Fw" if w else "Fa"] += F
                    sums["Mw" if w else "Ma"] += M
        Ic = R @ model.body_inertia[b] @ R.T
        m = model.body_mass[b]
        Fb = sums["Fb"]
        Fw, Tw = _capped(sums["Fw"], sums["Mw"] - np.cross(cm, sums["Fw"]), vcm - u, om, m, Ic, h)
        Fa, Ta = _capped(sums["Fa"], sums["Ma"] - np.cross(cm, sums["Fa"]), vcm, om, m, Ic, h)
        out[b, :3] = Fb + Fw + Fa
        out[b, 3:] = sums["Mb"] - np.cross(cm, Fb) + Tw + Ta
        vols[b] = sums["vol"]
    return out, vols, kinds


def _compare(seed, height, path=QUADRUPED):
    """The step's fluid stage against _reference for the quadruped (or the model at ``path``) in a
    random pose with its root ``height`` above the surface (0.2), random joint and body
    velocities; returns the triangle kinds (dry, wet, cut)."""
    model = tiphys.load_mjcf(path)
    water = tiphys.Water(level=0.2, current=(0.1, -0.05, 0.0), linear=2.0)
    sim = tiphys.Simulator(model, 1, water=water)
    random_quadruped_state(sim, seed, 0.2 + height)
    pos, xmat, com, vel = sim.body_pos()[0], sim.body_xmat()[0], sim.body_com()[0], sim.body_velocity()[0]
    wet = sim.wet_triangles()[0]  # in the current poses, on which the step's fluid stage runs
    sim.step(1)  # the fluid stage runs on the state before the step
    ref, vol, kinds = _reference(model, water, *(a.astype(float) for a in (pos, xmat, com, vel)), model.timestep)
    got = sim.fluid_force()[0]
    np.testing.assert_array_equal(wet.sum(), kinds[1] + kinds[2])
    assert sim.waterline_triangles()[0] == kinds[2]  # the triangles the step clipped
    fscale, tscale = np.abs(ref[:, :3]).max(), np.abs(ref[:, 3:]).max()
    np.testing.assert_allclose(got[:, :3], ref[:, :3], rtol=0, atol=1e-4 * fscale)
    np.testing.assert_allclose(got[:, 3:], ref[:, 3:], rtol=0, atol=1e-4 * tscale)
    np.testing.assert_allclose(sim.submerged_fraction()[0] * sim.body_volume, np.clip(vol, 0, sim.body_volume),
                               rtol=0, atol=1e-4 * sim.body_volume.max())
    return kinds


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fluid_forces_match_a_float64_reference_of_the_law(seed):
    """A quadruped (16 capsule and sphere geoms, 1,040 triangles) in a random pose across the surface,
    with random joint and body velocities, some 2 m from the origin: every body's fluid force,
    torque about its centre of mass and submerged volume equal an independent float64
    implementation of the law (each triangle moved to the world and clipped there) to float32
    precision: 1e-4 of the largest force, of the largest torque, and of the body's volume."""
    kinds = _compare(seed, 0.02)
    assert np.all(kinds >= 20), kinds  # across the surface: dry, wet and cut triangles all occur


@pytest.mark.parametrize("height", [-3.0, 3.0])
def test_a_body_clear_of_the_surface_matches_the_reference(height):
    """Wholly under water (its pressure integrals summed once per body) or wholly in air (drag
    only): the same agreement with the float64 reference, and no triangle clipped."""
    kinds = _compare(0, height)
    assert kinds[2] == 0 and kinds[1 if height > 0 else 0] == 0, kinds


# two boxes (12 triangles each) and a sphere (80): bodies of 12 and 92 triangles, padded to whole
# chunks of the fluid sweeps (16 and 96)
PADDED = """<mujoco model="padded">
  <worldbody>
    <body name="root" pos="0 0 0.2">
      <freejoint/>
      <geom type="box" size="0.3 0.1 0.05" density="600"/>
      <body name="arm" pos="0.3 0 0">
        <joint name="hinge" type="hinge" axis="0 1 0" range="-60 60"/>
        <geom type="box" size="0.15 0.05 0.05" pos="0.15 0 0" density="600"/>
        <geom type="sphere" size="0.08" pos="0.35 0 0" density="600"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.mark.parametrize("seed", [0, 1])
def test_bodies_padded_to_whole_chunks_match_the_reference(seed, tmp_path):
    """Bodies whose triangle counts are not multiples of the sweeps' chunk (12 and 92 triangles,
    padded with zero-area triangles to 16 and 96): forces, torques and submerged volumes agree
    with the float64 reference of the unpadded surface as for the quadruped, and wet_triangles
    reports the surface's own triangles in its order (the fluid stage sorts each body's triangles
    into slabs): each is wet exactly where one of its corners is under water."""
    path = tmp_path / "padded.xml"
    path.write_text(PADDED)
    kinds = _compare(seed, 0.0, str(path))
    assert kinds.sum() == 104 and kinds[2] > 0, kinds  # the surface's triangles, some of them cut
    model = tiphys.load_mjcf(str(path))
    sim = tiphys.Simulator(model, 1, water=tiphys.Water(level=0.2))
    random_quadruped_state(sim, seed, 0.2)
    tri, tri_body, _, _ = surface_triangles(model, 1)
    pos, xmat = sim.body_pos()[0].astype(float), sim.body_xmat()[0].astype(float)
    corners = np.einsum("tij,tkj->tki", xmat[tri_body], tri.reshape(-1, 3, 3)) + pos[tri_body][:, None, :]
    expected = (corners[:, :, 2] < 0.2).any(axis=1)  # at least partly under water
    assert 0 < expected.sum() < len(expected)
    np.testing.assert_array_equal(sim.wet_triangles()[0], expected)  # in the surface's own order


def test_chunk_bodies_keeps_every_triangle_and_adds_only_empty_ones(tmp_path):
    """Sorting into slabs and padding to whole chunks: every body's block starts at a chunk and holds
    whole chunks, each given triangle appears once at its index, the padding has no area and lies
    inside its chunk's bounds, and the rows of a body are the sums of its chunks' rows."""
    path = tmp_path / "padded.xml"
    path.write_text(PADDED)
    tri, _, body_tri, _ = surface_triangles(tiphys.load_mjcf(str(path)), 1)
    out, bt, index = chunk_bodies(tri, body_tri)
    assert np.all(bt[:, 0] % TRI_CHUNK == 0) and np.all(bt[:, 1] % TRI_CHUNK == 0)
    assert sorted(bt[1:, 1]) == [16, 96] and len(index) == len(tri) == 104
    np.testing.assert_array_equal(out[index], tri)
    padding = np.setdiff1d(np.arange(len(out)), index)
    rows = triangle_rows(out)
    assert len(padding) == 8 and np.all(rows[padding, TRI_AREA] == 0.0)
    fl = fluid_rows(rows, bt)
    nb = len(bt)
    for t in padding:
        ch = fl[nb + t // TRI_CHUNK]
        centre, half = ch[BFL_CENTER:BFL_CENTER + 3], ch[BFL_HALF:BFL_HALF + 3]
        assert np.all(np.abs(out[t].reshape(3, 3) - centre) <= half)
    for b, (adr, num) in enumerate(bt):
        if num:
            chunks = fl[nb + adr // TRI_CHUNK: nb + (adr + num) // TRI_CHUNK]
            np.testing.assert_allclose(chunks[:, BFL_AN:BFL_HALF].sum(axis=0), fl[b, BFL_AN:BFL_HALF], atol=1e-12)


def test_triangle_rows_are_the_triangles_integrals():
    """The precomputed rows of random triangles: area, unit normal (perpendicular to the edges,
    right-handed), centroid with A c = int p dA, n x Q with Q = int p p^T dA (so that (n x Q) r =
    n x (Q r)), and A c x n, against the edge midpoint rule (exact for polynomials of degree 2 on
    a triangle), 1e-12 relative; the radius just over the farthest corner's distance from c."""
    rng = np.random.default_rng(3)
    tri = rng.normal(size=(20, 9))
    rows = triangle_rows(tri)
    for r, t in zip(rows, tri):
        a, b, c = t.reshape(3, 3)
        an = 0.5 * np.cross(b - a, c - a)
        A = np.linalg.norm(an)
        mids = np.array([(a + b) / 2, (b + c) / 2, (c + a) / 2])
        first = A / 3.0 * mids.sum(axis=0)
        second = A / 3.0 * np.einsum("ki,kj->ij", mids, mids)
        n = r[TRI_NORMAL:TRI_NORMAL + 3]
        cen = r[TRI_CENTROID:TRI_CENTROID + 3]
        nxq = r[TRI_NXQ:TRI_NXQ + 9].reshape(3, 3)
        assert r[TRI_AREA] == pytest.approx(A, rel=1e-12)
        np.testing.assert_allclose(n, an / A, rtol=0, atol=1e-12)
        np.testing.assert_allclose(A * cen, first, rtol=0, atol=1e-12 * np.abs(first).max())
        for v in np.eye(3):
            np.testing.assert_allclose(nxq @ v, np.cross(n, second @ v), rtol=0, atol=1e-12 * np.abs(second).max())
        np.testing.assert_allclose(r[TRI_AREA_MOMENT:TRI_AREA_MOMENT + 3], A * np.cross(cen, n), rtol=1e-12)
        far = np.linalg.norm(t.reshape(3, 3) - cen, axis=1).max()
        assert far < r[TRI_RADIUS] < 1.001 * far  # every corner within it: the centroid's depth can decide
    assert triangle_rows(np.zeros((1, 9)))[0, TRI_AREA] == 0.0  # degenerate: skipped by the fluid stage
