"""Range sensors: rays from points on bodies, cast against every geom of the other bodies and of
the world (MuJoCo's rangefinder), batched over worlds.

A ray hits a primitive at its first point at or beyond the origin (a ray starting inside a geom
hits its far side); a plane only from the side its normal faces. Mesh geoms are not hit.
"""

import taichi as ti

from ..layout import (
    GEOM_BOX,
    GEOM_CAPSULE,
    GEOM_CYLINDER,
    GEOM_ELLIPSOID,
    GEOM_PLANE,
    GEOM_SPHERE,
    GF_POS,
    GF_QUAT,
    GF_SIZE,
    GI_BODY,
    GI_TYPE,
    RAYF_AXIS,
    RAYF_CUTOFF,
    RAYF_POS,
    RAYI_BODY,
)
from .spatial import func_quat_mat, func_vec3_at, func_vec4_at, vec3

MISS = 1e30


@ti.func
def func_first_root(a, b, c):
    """The smallest t >= 0 with a t^2 + 2 b t + c = 0 (a > 0), or MISS."""
    t = MISS
    disc = b * b - a * c
    if disc >= 0.0:
        s = ti.sqrt(disc)
        t0 = (-b - s) / a
        t1 = (-b + s) / a
        if t0 >= 0.0:
            t = t0
        elif t1 >= 0.0:
            t = t1
    return t


@ti.func
def func_ray_sphere(o, d, r):
    return func_first_root(d.dot(d), o.dot(d), o.dot(o) - r * r)


@ti.func
def func_ray_side(o, d, r, hl):
    """The first hit on the side of the z-axis cylinder of radius r within |z| <= hl, or MISS."""
    t = MISS
    a = d[0] * d[0] + d[1] * d[1]
    if a > 1e-12:
        b = o[0] * d[0] + o[1] * d[1]
        c = o[0] * o[0] + o[1] * o[1] - r * r
        disc = b * b - a * c
        if disc >= 0.0:
            s = ti.sqrt(disc)
            for k in ti.static(range(2)):
                tk = (-b - s) / a if k == 0 else (-b + s) / a
                if tk >= 0.0 and tk < t and ti.abs(o[2] + tk * d[2]) <= hl:
                    t = tk
    return t


@ti.func
def func_ray_caps(o, d, r, hl):
    """The first hit on the flat ends z = +-hl of the cylinder of radius r, or MISS."""
    t = MISS
    if ti.abs(d[2]) > 1e-12:
        for k in ti.static(range(2)):
            z = hl if k == 0 else -hl
            tk = (z - o[2]) / d[2]
            p = o + tk * d
            if tk >= 0.0 and tk < t and p[0] * p[0] + p[1] * p[1] <= r * r:
                t = tk
    return t


@ti.func
def func_ray_box(o, d, h):
    """Slab method: the first hit on the box of half sizes h, or MISS."""
    lo, hi = -MISS, MISS
    ok = True
    for k in ti.static(range(3)):
        if ti.abs(d[k]) < 1e-12:
            if ti.abs(o[k]) > h[k]:
                ok = False
        else:
            t0 = (-h[k] - o[k]) / d[k]
            t1 = (h[k] - o[k]) / d[k]
            lo = ti.max(lo, ti.min(t0, t1))
            hi = ti.min(hi, ti.max(t0, t1))
    t = MISS
    if ok and hi >= ti.max(lo, 0.0):
        t = lo if lo >= 0.0 else hi
    return t


@ti.func
def func_ray_geom(kind, size, o, d):
    """Distance along the unit ray (o, d), both in the geom's frame, to geom ``kind`` of ``size``."""
    t = MISS
    if kind == GEOM_PLANE:
        if o[2] >= 0.0 and d[2] < 0.0:
            t = -o[2] / d[2]
    elif kind == GEOM_SPHERE:
        t = func_ray_sphere(o, d, size[0])
    elif kind == GEOM_ELLIPSOID:  # a unit sphere once the axes are scaled; t is unchanged
        inv = vec3(1.0 / size[0], 1.0 / size[1], 1.0 / size[2])
        t = func_ray_sphere(o * inv, d * inv, 1.0)
    elif kind == GEOM_CAPSULE:
        r, hl = size[0], size[1]
        t = func_ray_side(o, d, r, hl)
        t = ti.min(t, func_ray_sphere(o - vec3(0.0, 0.0, hl), d, r))
        t = ti.min(t, func_ray_sphere(o + vec3(0.0, 0.0, hl), d, r))
    elif kind == GEOM_CYLINDER:
        t = ti.min(func_ray_side(o, d, size[0], size[1]), func_ray_caps(o, d, size[0], size[1]))
    elif kind == GEOM_BOX:
        t = func_ray_box(o, d, size)
    return t


@ti.kernel
def kernel_ranges(ray_i: ti.types.ndarray(), ray_f: ti.types.ndarray(), geom_i: ti.types.ndarray(),
                  geom_f: ti.types.ndarray(), xpos: ti.types.ndarray(), xmat: ti.types.ndarray(),
                  out: ti.types.ndarray()):
    """out (W, nray) <- each ray's distance to the first geom of another body (or the world) it
    hits, its cutoff if none is nearer."""
    for w, r in ti.ndrange(out.shape[0], out.shape[1]):
        b = ray_i[r, RAYI_BODY]
        o = xpos[w, b] + xmat[w, b] @ func_vec3_at(ray_f, r, RAYF_POS)
        d = xmat[w, b] @ func_vec3_at(ray_f, r, RAYF_AXIS)
        best = ray_f[r, RAYF_CUTOFF]
        for g in range(geom_i.shape[0]):
            gb = geom_i[g, GI_BODY]
            if gb != b:
                R = xmat[w, gb] @ func_quat_mat(func_vec4_at(geom_f, g, GF_QUAT))
                p = xpos[w, gb] + xmat[w, gb] @ func_vec3_at(geom_f, g, GF_POS)
                t = func_ray_geom(geom_i[g, GI_TYPE], func_vec3_at(geom_f, g, GF_SIZE), R.transpose() @ (o - p),
                                  R.transpose() @ d)
                best = ti.min(best, t)
        out[w, r] = best
