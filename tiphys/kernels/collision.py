"""Narrow-phase collision of one world: candidate contact points ("slots") of every pair.

Each pair kind yields a fixed number of candidate points (layout.PAIR_SLOTS); a candidate whose
separation is below the contact margin becomes an active contact. Normals point from geom1 to
geom2; the separation is negative when the geoms overlap.
"""

import taichi as ti

from ..layout import (
    CF_MU,
    CF_NORMAL,
    CF_POINT,
    CF_SEP,
    CI_BODY1,
    CI_BODY2,
    CI_GEOM1,
    CI_GEOM2,
    CI_SLOT,
    GF_FRICTION,
    GF_POS,
    GF_QUAT,
    GF_RBOUND,
    GF_SIZE,
    GI_BODY,
    GI_HULLADR,
    PAIR_BOX_BOX,
    PAIR_BOX_CAPSULE,
    PAIR_BOX_SPHERE,
    PAIR_CAPSULE_CAPSULE,
    PAIR_PLANE_BOX,
    PAIR_PLANE_CAPSULE,
    PAIR_PLANE_CYLINDER,
    PAIR_PLANE_ELLIPSOID,
    PAIR_PLANE_MESH,
    PAIR_PLANE_SPHERE,
    PAIR_SPHERE_CAPSULE,
    PAIR_SPHERE_SPHERE,
    PI_GEOM1,
    PI_GEOM2,
    PI_KIND,
    PI_SELF,
    PI_SLOTADR,
    PI_SLOTNUM,
    WP_FRICTION,
    WP_SELFCOLL,
)
from .spatial import func_quat_mat, func_vec3_at, func_vec4_at, vec3

BIG = 1e6
# distance tests done on squares (no square root) are widened by this (m), so that they pass a
# superset of what the exact test would; the narrow phase then decides as before
GUARD = 1e-4


@ti.func
def func_geom_pose(w, g, geom_i: ti.template(), geom_f: ti.template(), xpos: ti.template(), xmat: ti.template(),
                   gxpos: ti.template(), gxmat: ti.template()):
    """gxpos, gxmat (W, ngeom) <- geom g's world position and orientation (once per step: a geom
    takes part in several pairs and candidate points); returns the position."""
    b = geom_i[g, GI_BODY]
    R = xmat[w, b]
    p = xpos[w, b] + R @ func_vec3_at(geom_f, g, GF_POS)
    gxpos[w, g] = p
    gxmat[w, g] = R @ func_quat_mat(func_vec4_at(geom_f, g, GF_QUAT))
    return p


@ti.func
def func_sphere_sphere(c1, r1, c2, r2):
    d = c2 - c1
    dist = d.norm()
    n = vec3(0.0, 0.0, 1.0)
    if dist > 1e-9:
        n = d / dist
    sep = dist - r1 - r2
    return sep, c1 + n * (r1 + 0.5 * sep), n


@ti.func
def func_closest_on_segment(a, b, p):
    ab = b - a
    t = 0.0
    L2 = ab.dot(ab)
    if L2 > 1e-12:
        t = ti.min(ti.max((p - a).dot(ab) / L2, 0.0), 1.0)
    return a + t * ab


@ti.func
def func_segment_segment(p1, q1, p2, q2):
    """Closest points of segments p1q1 and p2q2 (Ericson, Real-Time Collision Detection 5.1.9)."""
    d1 = q1 - p1
    d2 = q2 - p2
    r = p1 - p2
    a = d1.dot(d1)
    e = d2.dot(d2)
    f = d2.dot(r)
    s = 0.0
    t = 0.0
    if a <= 1e-12 and e <= 1e-12:
        s = 0.0
        t = 0.0
    elif a <= 1e-12:
        t = ti.min(ti.max(f / e, 0.0), 1.0)
    else:
        c = d1.dot(r)
        if e <= 1e-12:
            s = ti.min(ti.max(-c / a, 0.0), 1.0)
        else:
            bb = d1.dot(d2)
            den = a * e - bb * bb
            if den > 1e-12:
                s = ti.min(ti.max((bb * f - c * e) / den, 0.0), 1.0)
            t = (bb * s + f) / e
            if t < 0.0:
                t = 0.0
                s = ti.min(ti.max(-c / a, 0.0), 1.0)
            elif t > 1.0:
                t = 1.0
                s = ti.min(ti.max((bb - c) / a, 0.0), 1.0)
    return p1 + d1 * s, p2 + d2 * t


@ti.func
def func_box_point(bpos, bR, size, p):
    """Separation of point p from a box, the box's outward normal there and the nearest surface point."""
    pl = bR.transpose() @ (p - bpos)
    q = ti.min(ti.max(pl, -size), size)
    d = pl - q
    dist = d.norm()
    sep = dist
    nl = vec3(0.0, 0.0, 1.0)
    if dist > 1e-9:
        nl = d / dist
    else:
        # inside: leave through the nearest face
        best = BIG
        for k in ti.static(range(3)):
            pen = size[k] - ti.abs(pl[k])
            if pen < best:
                best = pen
                nl = vec3(0.0)
                nl[k] = 1.0 if pl[k] >= 0 else -1.0
        sep = -best
        q = pl + nl * best
    return sep, bR @ nl, bpos + bR @ q


@ti.func
def func_slot(kind, k, g2, p1, R1, s1, p2, R2, s2, geom_i: ti.template(), hull: ti.template()):
    """Candidate k of the pair (g1, g2) at world poses (p1, R1), (p2, R2) with sizes s1, s2:
    separation, contact point and normal (g1 -> g2). Capsule pairs: func_capsule_capsule; plane and
    capsule: func_detect."""
    sep = BIG
    point = p2
    n = vec3(R1[0, 2], R1[1, 2], R1[2, 2])  # plane normal; replaced for geom-geom kinds
    ax2 = vec3(R2[0, 2], R2[1, 2], R2[2, 2])
    if kind == PAIR_PLANE_SPHERE:
        sep = n.dot(p2 - p1) - s2[0]
        point = p2 - n * (s2[0] + 0.5 * sep)
    elif kind == PAIR_PLANE_ELLIPSOID:
        nl = R2.transpose() @ n
        dn = vec3(s2[0] * nl[0], s2[1] * nl[1], s2[2] * nl[2])
        pl = -vec3(s2[0] * dn[0], s2[1] * dn[1], s2[2] * dn[2]) / ti.max(dn.norm(), 1e-12)
        point = p2 + R2 @ pl
        sep = n.dot(point - p1)
    elif kind == PAIR_PLANE_CYLINDER:
        u = -n + n.dot(ax2) * ax2
        if u.norm() < 1e-6:
            u = vec3(R2[0, 0], R2[1, 0], R2[2, 0])
        u = u.normalized()
        v = ax2.cross(u)
        cap = p2 + ax2 * (s2[1] if k < 4 else -s2[1])
        th = (k % 4) * 1.5707963267948966
        point = cap + s2[0] * (ti.cos(th) * u + ti.sin(th) * v)
        sep = n.dot(point - p1)
    elif kind == PAIR_PLANE_BOX:
        corner = vec3(s2[0] if (k & 1) else -s2[0], s2[1] if (k & 2) else -s2[1], s2[2] if (k & 4) else -s2[2])
        point = p2 + R2 @ corner
        sep = n.dot(point - p1)
    elif kind == PAIR_PLANE_MESH:
        point = p2 + R2 @ func_vec3_at(hull, geom_i[g2, GI_HULLADR] + k, 0)
        sep = n.dot(point - p1)
    elif kind == PAIR_SPHERE_SPHERE:
        sep, point, n = func_sphere_sphere(p1, s1[0], p2, s2[0])
    elif kind == PAIR_SPHERE_CAPSULE:
        c = func_closest_on_segment(p2 - ax2 * s2[1], p2 + ax2 * s2[1], p1)
        sep, point, n = func_sphere_sphere(p1, s1[0], c, s2[0])
    elif kind == PAIR_BOX_SPHERE or kind == PAIR_BOX_CAPSULE or kind == PAIR_BOX_BOX:
        # one point against one box, through one copy of func_box_point (the kernel's code size is
        # what start-up pays for): a sphere's centre or a capsule's end against box 1, or a corner
        # of one box against the other (box 2's corners first, then box 1's)
        bp, bR, bs = p1, R1, s1
        q = p2
        if kind == PAIR_BOX_CAPSULE:
            q = p2 + ax2 * s2[1] * (k - 1.0)
        elif kind == PAIR_BOX_BOX:
            kk = k % 8
            cp, cR, cs = p2, R2, s2
            if k >= 8:
                bp, bR, bs = p2, R2, s2
                cp, cR, cs = p1, R1, s1
            corner = vec3(cs[0] if (kk & 1) else -cs[0], cs[1] if (kk & 2) else -cs[1],
                          cs[2] if (kk & 4) else -cs[2])
            q = cp + cR @ corner
        d, nn, qs = func_box_point(bp, bR, bs, q)
        sep, n, point = d, nn, qs
        if kind != PAIR_BOX_BOX:  # a sphere: its surface is s2[0] closer, the point half-way
            sep = d - s2[0]
            point = qs + nn * 0.5 * sep
        elif k >= 8:  # box 1's corner against box 2: the normal flipped to go from geom1 to geom2
            n = -nn
    return sep, point, n


@ti.func
def func_capsule_capsule(p1, R1, s1, p2, R2, s2, margin):
    """Both candidates of a capsule pair (separation, point, normal of each): the closest points
    of the axes, and the end of capsule 1's axis farther from its closest point against capsule
    2's axis (a second point, for parallel capsules). The axes' closest points are found once.
    When the axes are farther apart than the radii and the margin (most of the dog's pairs that
    pass the bounding spheres), neither candidate can be a contact (the second point is no
    closer than the closest points): both are returned at separation BIG without more work."""
    ax1 = vec3(R1[0, 2], R1[1, 2], R1[2, 2])
    ax2 = vec3(R2[0, 2], R2[1, 2], R2[2, 2])
    a1, b1 = p1 - ax1 * s1[1], p1 + ax1 * s1[1]
    a2, b2 = p2 - ax2 * s2[1], p2 + ax2 * s2[1]
    c1, c2 = func_segment_segment(a1, b1, a2, b2)
    sep0, point0, n0 = BIG, c1, ax1
    sep1, point1, n1 = BIG, c1, ax1
    reach = s1[0] + s2[0] + margin + GUARD
    if (c2 - c1).dot(c2 - c1) <= reach * reach:
        sep0, point0, n0 = func_sphere_sphere(c1, s1[0], c2, s2[0])
        e1 = b1
        if (c1 - a1).norm() > (c1 - b1).norm():
            e1 = a1
        sep1, point1, n1 = func_sphere_sphere(e1, s1[0], func_closest_on_segment(a2, b2, e1), s2[0])
    return sep0, point0, n0, sep1, point1, n1


@ti.func
def func_add_contact(w, ncon, margin, sep, point, n, mu, slot, b1, b2, g1, g2, con_f: ti.template(),
                     con_i: ti.template()):
    """Append the candidate to the world's active contacts if closer than the margin and there is
    room; returns the new count."""
    if sep < margin and ncon < con_f.shape[1]:
        for a in ti.static(range(3)):
            con_f[w, ncon, CF_POINT + a] = point[a]
            con_f[w, ncon, CF_NORMAL + a] = n[a]
        con_f[w, ncon, CF_SEP] = sep
        con_f[w, ncon, CF_MU] = mu
        con_i[w, ncon, CI_SLOT] = slot
        con_i[w, ncon, CI_BODY1] = b1
        con_i[w, ncon, CI_BODY2] = b2
        con_i[w, ncon, CI_GEOM1] = g1
        con_i[w, ncon, CI_GEOM2] = g2
        ncon += 1
    return ncon


@ti.func
def func_detect(w, margin, maxg: ti.template(), pair_i: ti.template(), geom_i: ti.template(), geom_f: ti.template(),
                hull: ti.template(), world_f: ti.template(), xpos: ti.template(), xmat: ti.template(),
                gxpos: ti.template(), gxmat: ti.template(), con_f: ti.template(), con_i: ti.template()) -> int:
    """Fill the active-contact list of world w; returns how many (at most con_f.shape[1]). ``maxg``
    (a template, at least ngeom) sizes the thread-local copy of the geoms' bounding spheres."""
    # every geom's centre and bounding radius, thread-local: the broad phase reads them for each
    # pair (105 on the dog), and every ndarray read after a store first reloads the array's
    # address and shape
    cen = ti.Vector([0.0] * (4 * maxg))
    for g in range(geom_i.shape[0]):
        p = func_geom_pose(w, g, geom_i, geom_f, xpos, xmat, gxpos, gxmat)
        for a in ti.static(range(3)):
            cen[4 * g + a] = p[a]
        cen[4 * g + 3] = geom_f[g, GF_RBOUND]
    ncon = 0
    selfcoll = world_f[w, WP_SELFCOLL] > 0.5
    for pr in range(pair_i.shape[0]):
        g1 = pair_i[pr, PI_GEOM1]
        g2 = pair_i[pr, PI_GEOM2]
        kind = pair_i[pr, PI_KIND]
        if pair_i[pr, PI_SLOTNUM] == 0 or (pair_i[pr, PI_SELF] == 1 and not selfcoll):
            continue
        if kind >= PAIR_SPHERE_SPHERE:
            # broad phase on bounding spheres
            d = vec3(cen[4 * g1] - cen[4 * g2], cen[4 * g1 + 1] - cen[4 * g2 + 1], cen[4 * g1 + 2] - cen[4 * g2 + 2])
            reach = cen[4 * g1 + 3] + cen[4 * g2 + 3] + margin + GUARD
            if d.dot(d) > reach * reach:
                continue
        b1 = geom_i[g1, GI_BODY]  # only now: most pairs end at the broad phase
        b2 = geom_i[g2, GI_BODY]
        p1, p2 = gxpos[w, g1], gxpos[w, g2]
        mu = ti.max(geom_f[g1, GF_FRICTION], geom_f[g2, GF_FRICTION]) * world_f[w, WP_FRICTION]
        slot = pair_i[pr, PI_SLOTADR]
        if kind == PAIR_PLANE_CAPSULE:
            # the dog's ground pairs, on their own: through func_slot's chain of kinds, with both
            # orientations and sizes loaded, they took as long as all the other pairs together
            n = vec3(gxmat[w, g1][0, 2], gxmat[w, g1][1, 2], gxmat[w, g1][2, 2])
            ax2 = vec3(gxmat[w, g2][0, 2], gxmat[w, g2][1, 2], gxmat[w, g2][2, 2])
            r, hl = geom_f[g2, GF_SIZE], geom_f[g2, GF_SIZE + 1]
            for k in ti.static(range(2)):
                c = p2 + ax2 * (hl if k == 0 else -hl)
                sep = n.dot(c - p1) - r
                point = c - n * (r + 0.5 * sep)
                ncon = func_add_contact(w, ncon, margin, sep, point, n, mu, slot + k, b1, b2, g1, g2, con_f, con_i)
        else:
            R1, R2 = gxmat[w, g1], gxmat[w, g2]
            s1, s2 = func_vec3_at(geom_f, g1, GF_SIZE), func_vec3_at(geom_f, g2, GF_SIZE)
            if kind == PAIR_CAPSULE_CAPSULE:
                sep0, point0, n0, sep1, point1, n1 = func_capsule_capsule(p1, R1, s1, p2, R2, s2, margin)
                ncon = func_add_contact(w, ncon, margin, sep0, point0, n0, mu, slot, b1, b2, g1, g2, con_f, con_i)
                ncon = func_add_contact(w, ncon, margin, sep1, point1, n1, mu, slot + 1, b1, b2, g1, g2, con_f,
                                        con_i)
            else:
                for k in range(pair_i[pr, PI_SLOTNUM]):
                    sep, point, n = func_slot(kind, k, g2, p1, R1, s1, p2, R2, s2, geom_i, hull)
                    ncon = func_add_contact(w, ncon, margin, sep, point, n, mu, slot + k, b1, b2, g1, g2, con_f,
                                            con_i)
    return ncon
