"""Geometry of geoms: exact mass properties of primitives, meshes, and surface tessellations.

Sizes follow MuJoCo: sphere (r,), capsule and cylinder (r, half-length), box (half-extents),
ellipsoid (semi-axes). Capsule and cylinder axes are the geom's local z.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .layout import GEOM_BOX, GEOM_CAPSULE, GEOM_CYLINDER, GEOM_ELLIPSOID, GEOM_MESH, GEOM_SPHERE

if TYPE_CHECKING:
    import trimesh


class GeometryError(ValueError):
    """A geometry that cannot give a mass or a volume (bad size, open mesh, ...)."""


@dataclass(frozen=True)
class MassProps:
    """Mass properties of unit density: volume, centre of volume and inertia about it (geom frame)."""

    volume: float
    center: np.ndarray  # (3,)
    inertia: np.ndarray  # (3, 3) per unit density, about ``center``


def _check_size(kind: str, size, n: int) -> np.ndarray:
    s = np.asarray(size, dtype=float).ravel()
    if s.size < n or not np.all(np.isfinite(s[:n])) or np.any(s[:n] <= 0):
        raise GeometryError(f"{kind} needs {n} positive size value(s), got {list(s)}")
    return s[:n]


def primitive_mass_props(gtype: int, size) -> MassProps:
    """Exact volume and unit-density inertia of a primitive about its centre."""
    z = np.zeros(3)
    if gtype == GEOM_SPHERE:
        (r,) = _check_size("sphere", size, 1)
        v = 4.0 / 3.0 * np.pi * r**3
        return MassProps(v, z, np.eye(3) * 0.4 * v * r * r)
    if gtype == GEOM_BOX:
        a, b, c = _check_size("box", size, 3)
        v = 8.0 * a * b * c
        return MassProps(v, z, np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * v / 3.0)
    if gtype == GEOM_ELLIPSOID:
        a, b, c = _check_size("ellipsoid", size, 3)
        v = 4.0 / 3.0 * np.pi * a * b * c
        return MassProps(v, z, np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * v / 5.0)
    if gtype == GEOM_CYLINDER:
        r, h = _check_size("cylinder", size, 2)
        v = np.pi * r * r * 2 * h
        ixx = v * (r * r / 4.0 + h * h / 3.0)
        return MassProps(v, z, np.diag([ixx, ixx, v * r * r / 2.0]))
    if gtype == GEOM_CAPSULE:
        r, h = _check_size("capsule", size, 2)
        vc = np.pi * r * r * 2 * h
        vs = 4.0 / 3.0 * np.pi * r**3
        # two hemispherical caps: parallel-axis theorem about the capsule centre
        ixx = vc * (r * r / 4.0 + h * h / 3.0) + vs * (0.4 * r * r + h * h + 0.75 * h * r)
        izz = vc * r * r / 2.0 + vs * 0.4 * r * r
        return MassProps(vc + vs, z, np.diag([ixx, ixx, izz]))
    raise GeometryError(f"geom type {gtype} has no analytic mass properties")


def mesh_mass_props(mesh: trimesh.Trimesh, where: str = "mesh") -> MassProps:
    """Volume, centroid and unit-density inertia of a closed triangle mesh."""
    if len(mesh.faces) == 0:
        raise GeometryError(f"{where}: mesh has no triangles")
    if not mesh.is_watertight:
        raise GeometryError(f"{where}: mesh is not closed (watertight); a volume needs a closed mesh")
    m = mesh.copy()
    if m.volume < 0:
        m.invert()
    if m.volume <= 0:
        raise GeometryError(f"{where}: mesh encloses no volume")
    mp = m.mass_properties  # density 1 by default
    return MassProps(float(mp["volume"]), np.asarray(mp["center_mass"], float),
                     np.asarray(mp["inertia"], float))


def primitive_mesh(gtype: int, size, resolution: int = 1) -> trimesh.Trimesh:
    """A closed triangle mesh of a primitive (for the fluid and for rendering).

    ``resolution`` 1 is coarse (an icosphere of 80 faces, a capsule of 64, a cylinder of 32); each
    step up refines it.
    """
    import trimesh  # on first use: a model of primitives on land never needs it

    s = np.asarray(size, float)
    res = max(int(resolution), 1)
    if gtype == GEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=res, radius=s[0])
    if gtype == GEOM_ELLIPSOID:
        m = trimesh.creation.icosphere(subdivisions=res, radius=1.0)
        m.apply_scale(s[:3])
        return m
    if gtype == GEOM_BOX:
        return trimesh.creation.box(extents=2 * s[:3])
    if gtype == GEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=s[0], height=2 * s[1], sections=8 * res)
    if gtype == GEOM_CAPSULE:
        return trimesh.creation.capsule(height=2 * s[1], radius=s[0], count=[8 * res, 4 * res])
    raise GeometryError(f"geom type {gtype} has no tessellation")


def bounding_radius(gtype: int, size, hull: np.ndarray | None = None) -> float:
    s = np.asarray(size, float)
    if gtype == GEOM_SPHERE:
        return float(s[0])
    if gtype in (GEOM_CAPSULE,):
        return float(s[0] + s[1])
    if gtype == GEOM_CYLINDER:
        return float(np.hypot(s[0], s[1]))
    if gtype in (GEOM_BOX,):
        return float(np.linalg.norm(s[:3]))
    if gtype == GEOM_ELLIPSOID:
        return float(np.max(s[:3]))
    if gtype == GEOM_MESH and hull is not None:
        return float(np.max(np.linalg.norm(hull, axis=1)))
    return 0.0


def convex_hull_vertices(mesh: trimesh.Trimesh, max_vertices: int = 64) -> np.ndarray:
    """Vertices of the convex hull used for contact, thinned to at most ``max_vertices``.

    Thinning keeps the extreme points along many directions, so a mesh resting on a plane
    still has its lowest points as contact candidates.
    """
    hv = np.asarray(mesh.convex_hull.vertices, float)
    if len(hv) <= max_vertices:
        return hv
    import trimesh

    dirs = trimesh.creation.icosphere(subdivisions=3).vertices
    keep = np.unique(np.argmax(dirs @ hv.T, axis=1))
    if len(keep) > max_vertices:
        keep = keep[np.linspace(0, len(keep) - 1, max_vertices).astype(int)]
    return hv[keep]


__all__ = ["GeometryError", "MassProps", "primitive_mass_props", "mesh_mass_props", "primitive_mesh",
           "bounding_radius", "convex_hull_vertices", "GEOM_MESH"]
