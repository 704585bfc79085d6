"""Per-triangle hydrostatics and drag of one world (see tiphys/water.py for the law).

Everything is done in each body's own frame, where its triangles do not move: the depth below the
surface is a linear field there, d(p) = L - r3.p (L the body origin's depth, r3 the world's up axis
seen from the body). A triangle wholly under water or wholly in air then needs only the rows
water.triangle_rows precomputed (area A, normal n, centroid c, n x Q with Q the second moment, A c
x n): its pressure force is -rho g A dbar n and its moment about the body origin -rho g (L A c x n
+ (n x Q) r3), exactly the integrals of the law, so a body sums the constants of its wholly wet
triangles and applies L and r3 once; drag acts at the centroid. A body's triangles come in chunks
of TRI_CHUNK, slabs along the body's longest axis (water.chunk_bodies, padded to whole chunks with
zero-area triangles). Triangles whose corners' bounding sphere or box is clear of the surface cut
none: a whole body so (most of a swimming dog's), or else a chunk so (about half of those of a body
the waterline crosses). Wholly wet, their sums are the body's or the chunk's own, precomputed
(water.fluid_rows), and only the drag is swept per triangle; wholly dry, only the air drag. The
triangles of a chunk the surface may cut are swept once, without a branch, over rows stored column
by column, so that the loop vectorises (8 triangles at a time): each triangle's corners give its
depths, and every triangle is split at the waterline into three pieces, two of them empty when the
waterline does not cut it (func_cut_chunk). The waterline cuts two edges at known fractions, so the
pieces' areas and centroids follow without a cross product, and the depth field is linear, so the
wet part's pressure integrals are the lone corner's, or the whole triangle's (its rows) less that
corner's. Computing the clipping for every triangle of such a chunk, 8 at a time, is cheaper than
finding the few cut ones and clipping them one by one (2x on bench_water's floating quadruped,
docs/performance.md), and no triangle can be classified twice. A chunk's fixed count makes each
sweep one straight-line block of vector code whose running totals stay in registers; a loop over a
body's whole range was interleaved 4x by LLVM, 24 vector totals for 16 registers, and spent half
its instructions on spills. Forces are reduced per body
by the thread that owns the world (no atomics), turned into the world once per body, and taken
about the centre of mass through the short arm from the body origin. Drag is capped per body so
that its impulse in one step cannot reverse the body's velocity relative to the fluid (quadratic
drag on a light part at a large step would otherwise overshoot).
"""

import taichi as ti

from ..layout import BF_INERTIA, BF_IPOS, BF_MASS, WP_GRAVITY, WP_MASS
from ..water import (
    BFL_AN,
    BFL_ANC,
    BFL_AREA_MOMENT,
    BFL_CENTER,
    BFL_HALF,
    BFL_NXQ,
    BFL_RADIUS,
    FL_AIR_CD,
    FL_AIR_CF,
    FL_AIR_RHO,
    FL_BUOY,
    FL_CD,
    FL_CF,
    FL_CURRENT,
    FL_LEVEL,
    FL_LIN,
    FL_RHO,
    TRI_AREA,
    TRI_AREA_MOMENT,
    TRI_CENTROID,
    TRI_CHUNK,
    TRI_NORMAL,
    TRI_NXQ,
    TRI_RADIUS,
)
from .spatial import mat3, vec3


@ti.func
def func_drag(c, A, n, om_b, vo_b, kd, kf, lin):
    """Drag force on a flat patch (area A, outward unit normal n, centroid c, body frame) of a body
    whose origin moves at vo_b relative to the fluid and which turns at om_b; kd = rho Cd / 2,
    kf = rho Cf / 2, lin the linear coefficient. Without a branch (pressure drag only on the side
    facing the flow, through max(v.n, 0)), so that the loop over a body's triangles vectorises."""
    v = vo_b + om_b.cross(c)
    vn = v.dot(n)
    vp = ti.max(vn, 0.0)
    vt = v - vn * n
    return -(lin * A) * v - ((kd * A) * vp * vp) * n - ((kf * A) * vt.norm()) * vt


@ti.func
def func_drag_sweep(adr, end, tri: ti.template(), om_b, v_b, kd, kf, lin):
    """Drag force and moment about the body origin on triangles adr..end-1 (whole chunks), wholly
    in one fluid (coefficients kd, kf, lin; v_b the body origin's velocity relative to it, body
    frame)."""
    F, Mo = vec3(0.0), vec3(0.0)
    for ch in range((end - adr) // TRI_CHUNK):
        for q in range(TRI_CHUNK):
            t = adr + ch * TRI_CHUNK + q
            A = tri[TRI_AREA, t]
            c = vec3(tri[TRI_CENTROID, t], tri[TRI_CENTROID + 1, t], tri[TRI_CENTROID + 2, t])
            n = vec3(tri[TRI_NORMAL, t], tri[TRI_NORMAL + 1, t], tri[TRI_NORMAL + 2, t])
            f = func_drag(c, A, n, om_b, v_b, kd, kf, lin)
            F += f
            Mo += c.cross(f)
    return F, Mo


@ti.func
def func_wet_sums(fl: ti.template(), row, L, r3, sF: ti.template(), sK: ti.template(), sX: ti.template()):
    """Add the pressure integrals of the wholly wet triangles of rows ``row`` of fl (a body's or a
    chunk's): int d n dA = L sum(A n) - sum(A n c^T) r3 to sF, sum(A c x n) to sK, sum(n x Q) to sX."""
    for i in ti.static(range(3)):
        sK[i] += fl[row, BFL_AREA_MOMENT + i]
        sF[i] += L * fl[row, BFL_AN + i]
        for j in ti.static(range(3)):
            sF[i] -= fl[row, BFL_ANC + 3 * i + j] * r3[j]
            sX[i, j] += fl[row, BFL_NXQ + 3 * i + j]


@ti.func
def func_side(fl: ti.template(), row, L, r3):
    """1 where the triangles of rows ``row`` of fl (a body's or a chunk's, water.fluid_rows) are
    wholly under water, -1 wholly in air, 0 where the surface may cut them: their corners' sphere
    or box (rb bounds how far a corner's depth is from the centre's) against the surface."""
    cb = vec3(fl[row, BFL_CENTER], fl[row, BFL_CENTER + 1], fl[row, BFL_CENTER + 2])
    dcb = L - r3.dot(cb)
    hb = vec3(fl[row, BFL_HALF], fl[row, BFL_HALF + 1], fl[row, BFL_HALF + 2])
    rb = 1.01 * ti.min(fl[row, BFL_RADIUS], ti.abs(r3).dot(hb))
    side = 0
    if dcb > rb:
        side = 1
    elif dcb < -rb:
        side = -1
    return side


@ti.func
def func_cut_chunk(w, c0, L, r3, tri: ti.template(), om_b, vw_b, va_b, kd_w, kf_w, lin, kd_a, kf_a,
                   sF: ti.template(), sM: ti.template(), fw: ti.template(), mw: ti.template(), fa: ti.template(),
                   ma: ti.template(), ncut: ti.template()):
    """Add the fluid terms of a chunk of a body's triangles (c0..c0+TRI_CHUNK-1) that the surface may
    cut to the body's sums (sM: the wet part's whole moment integral, L and r3 applied), in one
    sweep without a branch, so that it vectorises (8 triangles at a time) and each triangle is
    classified once. Every triangle is split by the waterline into its lone corner (a, pab,
    pac) and the quad (pab, b, c, pac), itself the triangles (pab, b, c) and (pab, c, pac), of
    areas tb tc A, (1 - tb) A and tb (1 - tc) A (the waterline cuts ab and ac at fractions tb
    and tc; a is the only wet corner, or the only dry one). A triangle the waterline does not
    cut takes tb = tc = 1: its corner piece is then the whole triangle and the other two have
    no area. Pressure: the depth field is linear, so the wet part's integrals are the whole
    triangle's (from its rows) where at least two corners are wet, plus (a wet corner) or less
    (a dry one) the corner's in closed form. Drag acts once on the triangle's part in each
    fluid, at that part's centroid (the corner, and the quad's: the triangle's less the
    corner's, weighted by area), as on an uncut triangle at its centroid."""
    cuts = 0.0
    for q in range(TRI_CHUNK):
        t = c0 + q
        A = tri[TRI_AREA, t]
        c = vec3(tri[TRI_CENTROID, t], tri[TRI_CENTROID + 1, t], tri[TRI_CENTROID + 2, t])
        n = vec3(tri[TRI_NORMAL, t], tri[TRI_NORMAL + 1, t], tri[TRI_NORMAL + 2, t])
        p0 = vec3(tri[0, t], tri[1, t], tri[2, t])
        p1 = vec3(tri[3, t], tri[4, t], tri[5, t])
        p2 = vec3(tri[6, t], tri[7, t], tri[8, t])
        d0, d1, d2 = L - r3.dot(p0), L - r3.dot(p1), L - r3.dot(p2)
        w0, w1, w2 = ti.select(d0 > 0, 1.0, 0.0), ti.select(d1 > 0, 1.0, 0.0), ti.select(d2 > 0, 1.0, 0.0)
        nw = w0 + w1 + w2
        cut = ti.select(nw > 0.5 and nw < 2.5, 1.0, 0.0)
        one = ti.select(nw < 1.5, 1.0, 0.0)  # at most one wet corner: the lone corner is the wet one
        # the lone corner first, keeping the winding: a (b, c) in cyclic order (any corner when
        # none is cut)
        l1 = ti.abs(w1 - one) < 0.5
        l2 = ti.abs(w2 - one) < 0.5
        xa = ti.select(l2, p2, ti.select(l1, p1, p0))
        xb = ti.select(l2, p0, ti.select(l1, p2, p1))
        xc = ti.select(l2, p1, ti.select(l1, p0, p2))
        da = ti.select(l2, d2, ti.select(l1, d1, d0))
        db = ti.select(l2, d0, ti.select(l1, d2, d1))
        dc = ti.select(l2, d1, ti.select(l1, d0, d2))
        tb = ti.select(cut > 0.5, da / ti.select(cut > 0.5, da - db, 1.0), 1.0)
        tc = ti.select(cut > 0.5, da / ti.select(cut > 0.5, da - dc, 1.0), 1.0)
        pab = xa + tb * (xb - xa)
        pac = xa + tc * (xc - xa)
        A1 = tb * tc * A
        # pressure: the whole triangle's rows where at least two corners are wet; the corner's
        # integrals added (a wet corner) or taken away (a dry one) where the waterline cuts
        whole = ti.select(nw > 1.5, 1.0, 0.0)
        dbar = L - r3.dot(c)
        sF += (whole * A * dbar) * n
        for i in ti.static(range(3)):
            m = L * tri[TRI_AREA_MOMENT + i, t]
            for j in ti.static(range(3)):
                m += tri[TRI_NXQ + 3 * i + j, t] * r3[j]
            sM[i] += whole * m
        sc = cut * (2.0 * one - 1.0)
        sF += (sc * A1 * da / 3.0) * n
        sM += ((sc * A1 * da / 12.0) * (2.0 * xa + pab + pac)).cross(n)
        # drag on the corner in its own fluid and on the quad in the other, each at its centroid;
        # with no quad (Aq = 0, an uncut triangle) the quad's drag is zero
        inw = da > 0
        v1 = ti.select(inw, vw_b, va_b)
        vq = ti.select(inw, va_b, vw_b)
        kd1, kdq = ti.select(inw, kd_w, kd_a), ti.select(inw, kd_a, kd_w)
        kf1, kfq = ti.select(inw, kf_w, kf_a), ti.select(inw, kf_a, kf_w)
        lin1, linq = ti.select(inw, lin, 0.0), ti.select(inw, 0.0, lin)
        x1 = (xa + pab + pac) / 3.0
        Aq = A - A1
        xq = ti.select(Aq > 0.0, (A * c - A1 * x1) / ti.select(Aq > 0.0, Aq, 1.0), c)
        F1 = func_drag(x1, A1, n, om_b, v1, kd1, kf1, lin1)
        Fq = func_drag(xq, Aq, n, om_b, vq, kdq, kfq, linq)
        M1 = x1.cross(F1)
        Mq = xq.cross(Fq)
        fw += ti.select(inw, F1, Fq)
        mw += ti.select(inw, M1, Mq)
        fa += ti.select(inw, Fq, F1)
        ma += ti.select(inw, Mq, M1)
        cuts += cut
    ncut[w] = ncut[w] + ti.cast(cuts, ti.i32)


@ti.func
def func_fluid(w, h, body_i: ti.template(), body_f: ti.template(), world_f: ti.template(), xpos: ti.template(),
               xmat: ti.template(), cvel: ti.template(), tri: ti.template(),
               body_tri: ti.template(), fl: ti.template(), fluid_f: ti.template(), xfrc_fluid: ti.template(),
               subvol: ti.template(), ncut: ti.template()):
    """xfrc_fluid[w, b] <- fluid force and torque about each body's centre of mass; subvol <- the
    submerged volume of each body; ncut[w] <- the triangles cut by the waterline. ``tri`` is
    (TRI_N, ntri), column by column; fl the bodies' and then the chunks' rows (water.fluid_rows)."""
    ncut[w] = 0
    level = fluid_f[w, FL_LEVEL]
    rho_w = fluid_f[w, FL_RHO]
    rho_g = rho_w * ti.max(-world_f[w, WP_GRAVITY + 2], 0.0) * fluid_f[w, FL_BUOY]
    u = vec3(fluid_f[w, FL_CURRENT], fluid_f[w, FL_CURRENT + 1], fluid_f[w, FL_CURRENT + 2])
    lin = fluid_f[w, FL_LIN]
    kd_w, kf_w = 0.5 * rho_w * fluid_f[w, FL_CD], 0.5 * rho_w * fluid_f[w, FL_CF]
    rho_a = fluid_f[w, FL_AIR_RHO]
    kd_a, kf_a = 0.5 * rho_a * fluid_f[w, FL_AIR_CD], 0.5 * rho_a * fluid_f[w, FL_AIR_CF]
    for b in range(1, body_i.shape[0]):
        R = xmat[w, b]
        o = xpos[w, b]
        om = vec3(cvel[w, b][0], cvel[w, b][1], cvel[w, b][2])
        v0 = vec3(cvel[w, b][3], cvel[w, b][4], cvel[w, b][5])
        Rt = R.transpose()
        r3 = vec3(R[2, 0], R[2, 1], R[2, 2])
        L = level - o[2]
        om_b = Rt @ om
        vo = v0 + om.cross(o)  # velocity of the body origin
        vw_b = Rt @ (vo - u)
        va_b = Rt @ vo
        # body frame sums: int d n dA and int d p x n dA (wet parts), water drag and air drag force
        # and moment about the body origin
        sF, sM, fw, mw, fa, ma = vec3(0.0), vec3(0.0), vec3(0.0), vec3(0.0), vec3(0.0), vec3(0.0)
        sK, sX = vec3(0.0), mat3(0.0)  # the wholly wet body or chunks: their sums of A c x n and n x Q
        # triangles whose corners' sphere or box is clear of the surface are not cut: wholly wet,
        # their pressure integrals are their summed rows (what func_cut_chunk would add up); either
        # way only the drag is per triangle. A body clear of it (most of a swimming dog's) is swept
        # whole, with its own rows; a body it may cut chunk by chunk, with each chunk's
        adr = body_tri[b, 0]
        end = adr + body_tri[b, 1]
        whole = func_side(fl, b, L, r3)
        if whole > 0:
            func_wet_sums(fl, b, L, r3, sF, sK, sX)
            if kd_w + kf_w + lin > 0.0:
                fw, mw = func_drag_sweep(adr, end, tri, om_b, vw_b, kd_w, kf_w, lin)
        elif whole < 0:
            if kd_a + kf_a > 0.0:
                fa, ma = func_drag_sweep(adr, end, tri, om_b, va_b, kd_a, kf_a, 0.0)
        else:
            for ch in range(adr // TRI_CHUNK, end // TRI_CHUNK):
                c0 = ch * TRI_CHUNK
                row = body_i.shape[0] + ch
                side = func_side(fl, row, L, r3)
                if side == 0:
                    func_cut_chunk(w, c0, L, r3, tri, om_b, vw_b, va_b, kd_w, kf_w, lin, kd_a, kf_a,
                                   sF, sM, fw, mw, fa, ma, ncut)
                else:
                    wet = side > 0
                    if wet:
                        func_wet_sums(fl, row, L, r3, sF, sK, sX)
                    kd, kf, ln = ti.select(wet, kd_w, kd_a), ti.select(wet, kf_w, kf_a), ti.select(wet, lin, 0.0)
                    if kd + kf + ln > 0.0:
                        F, Mo = func_drag_sweep(c0, c0 + TRI_CHUNK, tri, om_b, ti.select(wet, vw_b, va_b), kd, kf,
                                                ln)
                        if wet:
                            fw += F
                            mw += Mo
                        else:
                            fa += F
                            ma += Mo
        sM += L * sK + sX @ r3  # int d p x n dA = L A c x n + (n x Q) r3 for d = L - r3.p
        # about the centre of mass (ipos from the body origin) and capped, still in the body frame
        # (the cap depends only on norms and projections), then into the world once
        ipos = vec3(body_f[b, BF_IPOS], body_f[b, BF_IPOS + 1], body_f[b, BF_IPOS + 2])
        Fb = -rho_g * sF
        Tb = Fb.cross(ipos) - rho_g * sM
        ms = world_f[w, WP_MASS]
        m = body_f[b, BF_MASS] * ms
        Ib = mat3(0.0)
        for r in ti.static(range(3)):
            for c in ti.static(range(3)):
                Ib[r, c] = body_f[b, BF_INERTIA + 3 * r + c] * ms
        vi = om_b.cross(ipos)  # the centre of mass's velocity less the origin's
        Fw, Tw = func_capped(fw, fw.cross(ipos) + mw, vw_b + vi, om_b, m, Ib, h)
        Fa, Ta = func_capped(fa, fa.cross(ipos) + ma, va_b + vi, om_b, m, Ib, h)
        F = R @ (Fb + Fw + Fa)
        T = R @ (Tb + Tw + Ta)
        for k in ti.static(range(3)):
            xfrc_fluid[w, b, k] = F[k]
            xfrc_fluid[w, b, 3 + k] = T[k]
        subvol[w, b] = -r3.dot(sF)  # int d n_z dA over the wet surface is minus the volume below


@ti.func
def func_capped(F, T, vrel, om, m, Ic, h):
    """Drag force F and torque T about the centre of mass, each scaled so that one step's impulse
    cannot reverse the velocity (vrel, om) relative to the fluid (Ic the inertia about the centre
    of mass, all in one frame)."""
    fn = F.norm()
    if fn > 1e-12 and h * fn > m * ti.abs(vrel.dot(F / fn)):
        F *= m * ti.abs(vrel.dot(F / fn)) / (h * fn)
    tn = T.norm()
    if tn > 1e-12:
        e = T / tn
        lim = ti.abs(om.dot(e)) * e.dot(Ic @ e)
        if h * tn > lim:
            T *= lim / (h * tn)
    return F, T


@ti.func
def func_wet(w, body_i: ti.template(), xpos: ti.template(), xmat: ti.template(), tri: ti.template(),
             body_tri: ti.template(), fluid_f: ti.template(), wet: ti.template()):
    """wet[w, t] <- 1 where triangle t is at least partly under water (as func_fluid decides it)."""
    level = fluid_f[w, FL_LEVEL]
    for b in range(1, body_i.shape[0]):
        R = xmat[w, b]
        r3 = vec3(R[2, 0], R[2, 1], R[2, 2])
        L = level - xpos[w, b][2]
        adr = body_tri[b, 0]
        for t in range(adr, adr + body_tri[b, 1]):
            c = vec3(tri[TRI_CENTROID, t], tri[TRI_CENTROID + 1, t], tri[TRI_CENTROID + 2, t])
            dbar = L - r3.dot(c)
            nwet = 3 if dbar > 0 else 0
            if ti.abs(dbar) <= tri[TRI_RADIUS, t]:
                nwet = 0
                for k in ti.static(range(3)):
                    if L - r3.dot(vec3(tri[3 * k, t], tri[3 * k + 1, t], tri[3 * k + 2, t])) > 0:
                        nwet += 1
            wet[w, t] = 1 if nwet > 0 else 0
