"""A body of water (and the air above it) acting on the surface triangles of every body.

    water = tiphys.Water(level=0.0, density=1000.0)
    sim = tiphys.Simulator(model, n_worlds, water=water)
    sim.set_fluid_params(buoyancy=[1, 0], pressure_drag=[1, 2])   # per world, for ablations

The law (exactly as in ``kernels/fluid.py``; see docs/physics.md): hydrostatic pressure
``rho g depth`` integrated exactly over the part of each triangle below the surface (clipped at
the waterline), pressure drag ``-1/2 rho Cd A (v.n)^2 n`` on triangles facing the relative flow,
skin friction ``-1/2 rho Cf A |v_t| v_t`` and an optional linear term ``-c_lin A v``, on the wet
part for water and the dry part for air. Primitives are tessellated and scaled to their exact
volume (radially for capsules and cylinders), so floating depths do not depend on the tessellation.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from . import geometry as geo
from .layout import GEOM_CAPSULE, GEOM_CYLINDER, GEOM_MESH, GEOM_PLANE
from .rotations import quat_to_mat

# fluid_f columns (per world)
FL_LEVEL, FL_RHO, FL_BUOY, FL_CD, FL_CF, FL_LIN, FL_AIR_RHO, FL_CURRENT = 0, 1, 2, 3, 4, 5, 6, 7
FL_AIR_CD, FL_AIR_CF = 10, 11
FL_N = 12
# columns of the model's per-triangle rows (body frame): the vertices, then what the fluid stage
# needs for a triangle wholly under water or wholly in air, precomputed: area A (0 if degenerate),
# unit outward normal n, centroid c, n x Q with Q = int p p^T dA its second moment of area (3x3, row
# by row), A c x n, and the largest distance of a corner from c (a little over, for rounding). The
# depth field is linear, so a wholly wet triangle's pressure integrals are linear in these
# (kernels/fluid.py); only triangles within that distance of the surface need their corners.
TRI_VERTS, TRI_AREA, TRI_NORMAL, TRI_CENTROID, TRI_NXQ, TRI_AREA_MOMENT, TRI_RADIUS = 0, 9, 10, 13, 16, 25, 28
TRI_N = 29
# each body's triangles are padded to a multiple of this with zero-area ones (chunk_bodies), so that
# the fluid stage runs in chunks of a fixed count: LLVM then makes a chunk's sweep one straight-line
# block of vector code, not a loop interleaved 4x whose running totals spill, and a chunk clear of
# the surface needs no clipping (fluid_rows)
TRI_CHUNK = 16
# columns of the per-body and per-chunk rows (fluid_rows; body frame), for a body's triangles or a
# chunk of them wholly under water or wholly in air:
# the centre of its corners' bounding box, the radius of a sphere about it around the corners, the
# sums over its triangles of what a wholly wet triangle adds to the pressure integrals: A n, A n c^T
# (row by row), A c x n, n x Q; and the box's half extents (for an elongated body, a tighter bound
# than the sphere on how far its corners reach towards the surface)
BFL_CENTER, BFL_RADIUS, BFL_AN, BFL_ANC, BFL_AREA_MOMENT, BFL_NXQ, BFL_HALF = 0, 3, 4, 7, 16, 19, 28
BFL_N = 31


@dataclass(frozen=True)
class Water:
    """Water below ``level`` (m, world z) and air above it.

    cd: pressure-drag coefficient per unit of facing area. With this Newtonian (impact) law a
        sphere's overall drag coefficient is cd/2 and a flat plate's is cd: cd = 1 gives 0.5 for a
        sphere (measured: 0.47 at Re 1e4-1e5) and 1.0 for a plate broadside (measured 1.17-1.28).
    cf: skin-friction coefficient on the tangential flow (0.01: turbulent flat plate at Re ~1e5).
    linear: linear viscous coefficient (N s/m^3, per unit area), 0 by default.
    current: uniform water velocity (m/s). Air is still.
    resolution: tessellation of primitives (1 coarse: an 80-face icosphere).
    """

    level: float = 0.0
    density: float = 1000.0
    buoyancy: bool = True
    drag: bool = True
    cd: float = 1.0
    cf: float = 0.01
    linear: float = 0.0
    current: tuple = (0.0, 0.0, 0.0)
    air: bool = True
    air_density: float = 1.2
    resolution: int = 1

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            vals = np.atleast_1d(np.asarray(v, dtype=float))
            if not np.all(np.isfinite(vals)):
                raise ValueError(f"Water.{f.name} must be finite, got {v!r}")
        for name in ("density", "cd", "cf", "linear", "air_density"):
            if getattr(self, name) < 0:
                raise ValueError(f"Water.{name} must be non-negative, got {getattr(self, name)}")
        if len(self.current) != 3:
            raise ValueError(f"Water.current needs 3 components, got {self.current!r}")
        if int(self.resolution) < 1:
            raise ValueError("Water.resolution must be at least 1")

    def world_row(self) -> np.ndarray:
        """The per-world parameter row these settings give (see FL_* columns)."""
        r = np.zeros(FL_N)
        drag = 1.0 if self.drag else 0.0
        air = 1.0 if self.air else 0.0
        r[FL_LEVEL], r[FL_RHO], r[FL_BUOY] = self.level, self.density, 1.0 if self.buoyancy else 0.0
        r[FL_CD], r[FL_CF], r[FL_LIN] = self.cd * drag, self.cf * drag, self.linear * drag
        r[FL_AIR_RHO] = self.air_density * air
        r[FL_AIR_CD], r[FL_AIR_CF] = self.cd * drag, self.cf * drag
        r[FL_CURRENT:FL_CURRENT + 3] = self.current
        return r


def air(top: float = 100.0, density: float = 1.204, cd: float = 1.0, cf: float = 0.01, wind=(0.0, 0.0, 0.0),
        resolution: int = 1) -> Water:
    """Air as the fluid: a medium of ``density`` (kg/m^3; 1.204 at 20 C and sea level) filling space
    from the ground up to ``top`` (m), with the water's per-triangle law: buoyancy rho g V on every
    body in it (an envelope of helium floats at the weight of the air it displaces), pressure drag
    and skin friction against the relative ``wind`` (m/s; per world and in time with
    ``Simulator.set_fluid_params(current=...)``, e.g. for gusts). Above ``top`` nothing acts."""
    return Water(level=top, density=density, cd=cd, cf=cf, current=tuple(wind), air=False, resolution=resolution)


def surface_triangles(model, resolution: int = 1, return_geom: bool = False, static: bool = False):
    """Every non-world geom's closed surface, in its body's frame, grouped by body (with ``static``
    also the world body's geoms but planes, as body 0's: walls to draw, which the fluid never sees).

    Returns (tri (ntri, 9) vertex coordinates, tri_body (ntri,), body_tri (nbody, 2) first
    triangle and count, body_volume (nbody,) enclosed volume of the triangles), and with
    ``return_geom`` also tri_geom (ntri,), the geom each triangle belongs to."""
    per_body = [[] for _ in range(model.nbody)]
    vol = np.zeros(model.nbody)
    for g in range(model.ngeom):
        b = model.geom_body[g]
        t = model.geom_type[g]
        if (b == 0 and not static) or t == GEOM_PLANE:
            continue
        if t == GEOM_MESH:
            mesh = model.geom_mesh[g]
            v, f = np.asarray(mesh.vertices, float), np.asarray(mesh.faces)
            if mesh.volume < 0:
                f = f[:, ::-1]
        else:
            mesh = geo.primitive_mesh(t, model.geom_size[g], resolution)
            ratio = geo.primitive_mass_props(t, model.geom_size[g]).volume / mesh.volume
            v = np.asarray(mesh.vertices, float)
            if t in (GEOM_CAPSULE, GEOM_CYLINDER):
                v = v * np.array([np.sqrt(ratio), np.sqrt(ratio), 1.0])  # keep the length, fix the section
            else:
                v = v * ratio ** (1.0 / 3.0)
            f = np.asarray(mesh.faces)
        R = quat_to_mat(model.geom_quat[g])
        vb = v @ R.T + model.geom_pos[g]
        tri = vb[f]  # (nf, 3, 3)
        per_body[b].append((tri.reshape(-1, 9), np.full(len(tri), g)))
        vol[b] += abs(_volume(tri))
    body_tri = np.zeros((model.nbody, 2), int)
    chunks, tri_body, tri_geom, n = [], [], [], 0
    for b in range(model.nbody):
        if per_body[b]:
            t = np.concatenate([c[0] for c in per_body[b]])
            body_tri[b] = (n, len(t))
            chunks.append(t)
            tri_body.append(np.full(len(t), b))
            tri_geom.append(np.concatenate([c[1] for c in per_body[b]]))
            n += len(t)
    tri = np.concatenate(chunks) if chunks else np.zeros((1, 9))
    out = (tri, (np.concatenate(tri_body) if tri_body else np.zeros(1, int)), body_tri, vol)
    if return_geom:
        return (*out, np.concatenate(tri_geom) if tri_geom else np.zeros(1, int))
    return out


def chunk_bodies(tri: np.ndarray, body_tri: np.ndarray, chunk: int = TRI_CHUNK):
    """Each body's block of triangles (ntri, 9) in chunks of ``chunk``: sorted by their centroids
    along the block's longest axis (the principal axis of the centroids), so that a chunk is a
    slab of the body and the fluid stage can tell a slab clear of the surface from one the
    waterline may cut (fluid_rows), then padded to whole chunks with degenerate triangles, all
    three corners at the last triangle's first corner: no area, so no fluid force, and no change
    to the last chunk's bounds. Returns (tri, body_tri, index), index (ntri,) the position of each
    given triangle in the returned ones."""
    blocks, index, out_bt, n = [], [], np.zeros_like(body_tri), 0
    for b, (adr, num) in enumerate(body_tri):
        if num == 0:
            continue
        t = tri[adr:adr + num]
        cen = t.reshape(-1, 3, 3).mean(axis=1)
        cen = cen - cen.mean(axis=0)
        axis = np.linalg.svd(cen, full_matrices=False)[2][0] if num > 1 else np.zeros(3)
        axis = axis * (1.0 if axis[np.argmax(np.abs(axis))] >= 0 else -1.0)  # one sign on every machine
        order = np.argsort(cen @ axis, kind="stable")
        pad = -num % chunk
        blocks += [t[order], np.tile(np.tile(t[order[-1], :3], 3), (pad, 1))]
        where = np.empty(num, int)
        where[order] = np.arange(n, n + num)
        index.append(where)
        out_bt[b] = (n, num + pad)
        n += num + pad
    if not blocks:
        return tri, body_tri, np.zeros(0, int)
    return np.concatenate(blocks), out_bt, np.concatenate(index)


def fluid_rows(rows: np.ndarray, body_tri: np.ndarray, chunk: int = TRI_CHUNK) -> np.ndarray:
    """(nbody + ntri / chunk, BFL_N): body_rows of each body, then of each chunk of ``chunk``
    triangles (their bounds, and the pressure integrals of their triangles wholly wet): the fluid
    stage treats a body clear of the surface whole, and a body it may cut chunk by chunk."""
    starts = np.arange(0, len(rows), chunk)
    chunks = body_rows(rows, np.stack([starts, np.full(len(starts), chunk)], axis=1))
    return np.concatenate([body_rows(rows, body_tri), chunks])


def triangle_rows(tri: np.ndarray) -> np.ndarray:
    """(ntri, TRI_N) rows for the fluid stage from (ntri, 9) body-frame vertex coordinates."""
    p = np.asarray(tri, float).reshape(-1, 3, 3)
    an = 0.5 * np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    A = np.linalg.norm(an, axis=1)
    ok = A > 1e-14
    n = np.where(ok[:, None], an / np.where(ok, A, 1.0)[:, None], 0.0)
    A = np.where(ok, A, 0.0)
    c = p.mean(axis=1)
    s = p.sum(axis=1)
    # int p p^T dA over a triangle = A / 12 (sum_i p_i p_i^T + (sum_i p_i)(sum_i p_i)^T)
    Q = A[:, None, None] / 12.0 * (np.einsum("tki,tkj->tij", p, p) + np.einsum("ti,tj->tij", s, s))
    rows = np.zeros((len(p), TRI_N))
    rows[:, TRI_VERTS:TRI_VERTS + 9] = p.reshape(-1, 9)
    rows[:, TRI_AREA] = A
    rows[:, TRI_NORMAL:TRI_NORMAL + 3] = n
    rows[:, TRI_CENTROID:TRI_CENTROID + 3] = c
    rows[:, TRI_NXQ:TRI_NXQ + 9] = np.cross(n[:, :, None], Q, axisa=1, axisb=1, axisc=1).reshape(-1, 9)
    rows[:, TRI_AREA_MOMENT:TRI_AREA_MOMENT + 3] = A[:, None] * np.cross(c, n)
    rad = np.linalg.norm(p - c[:, None, :], axis=2).max(axis=1)
    rows[:, TRI_RADIUS] = rad * (1.0 + 1e-4) + 1e-7  # float32 corners and centroid must stay inside
    return rows


def body_rows(rows: np.ndarray, body_tri: np.ndarray) -> np.ndarray:
    """(nbody, BFL_N) per-body rows from the triangle rows (ntri, TRI_N) and body_tri (nbody, 2).

    The sums are taken in float64 here, once: a wholly wet body's pressure integrals are then
    L * sum(A n) - sum(A n c^T) r3 and L * sum(A c x n) + sum(n x Q) r3 (kernels/fluid.py)."""
    out = np.zeros((len(body_tri), BFL_N))
    for b, (adr, num) in enumerate(body_tri):
        if num == 0:
            continue
        r = rows[adr:adr + num]
        p = r[:, TRI_VERTS:TRI_VERTS + 9].reshape(-1, 3)
        lo, hi = p.min(axis=0), p.max(axis=0)
        center = 0.5 * (lo + hi)
        A, n, c = r[:, TRI_AREA], r[:, TRI_NORMAL:TRI_NORMAL + 3], r[:, TRI_CENTROID:TRI_CENTROID + 3]
        out[b, BFL_CENTER:BFL_CENTER + 3] = center
        # a little over, as for a triangle: float32 corners must stay inside
        out[b, BFL_RADIUS] = np.linalg.norm(p - center, axis=1).max() * (1.0 + 1e-4) + 1e-7
        out[b, BFL_HALF:BFL_HALF + 3] = 0.5 * (hi - lo) * (1.0 + 1e-4) + 1e-7
        out[b, BFL_AN:BFL_AN + 3] = (A[:, None] * n).sum(axis=0)
        out[b, BFL_ANC:BFL_ANC + 9] = np.einsum("t,ti,tj->ij", A, n, c).reshape(9)
        out[b, BFL_AREA_MOMENT:BFL_AREA_MOMENT + 3] = r[:, TRI_AREA_MOMENT:TRI_AREA_MOMENT + 3].sum(axis=0)
        out[b, BFL_NXQ:BFL_NXQ + 9] = r[:, TRI_NXQ:TRI_NXQ + 9].sum(axis=0)
    return out


def _volume(tri: np.ndarray) -> float:
    return float(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6.0)
