"""Per-triangle hydrostatics and drag of one world (see tiphys/water.py for the law).

For each body, each of its surface triangles is moved to the world, clipped exactly at the
waterline into at most two wet and two dry sub-triangles, and each sub-triangle contributes:
wet ones the exact integral of the hydrostatic pressure rho g depth (force and moment, with the
moment from the closed-form integral of a linear field over a triangle) and water drag; dry
ones air drag. Forces are reduced per body by the thread that owns the world: no atomics.
Drag is capped per body so that its impulse in one step cannot reverse the body's velocity
relative to the fluid (quadratic drag on a light part at a large step would otherwise overshoot).
"""

import taichi as ti

from ..layout import BF_INERTIA, BF_MASS, WP_GRAVITY, WP_MASS
from ..water import FL_AIR_CD, FL_AIR_CF, FL_AIR_RHO, FL_BUOY, FL_CD, FL_CF, FL_CURRENT, FL_LEVEL, FL_LIN, FL_RHO
from .spatial import mat3, vec3

vec12 = ti.types.vector(12, float)


@ti.func
def func_drag(xc, A, n, vel_ang, vel_lin, u, rho, cd, cf, lin):
    """Drag force on a flat patch (area A, outward unit normal n, centroid xc) in a fluid moving at u."""
    v = vel_lin + vel_ang.cross(xc) - u
    vn = v.dot(n)
    F = -lin * A * v
    if vn > 0:
        F -= 0.5 * rho * cd * A * vn * vn * n
    vt = v - vn * n
    F -= 0.5 * rho * cf * A * vt.norm() * vt
    return F


@ti.func
def func_patch(x0, x1, x2, d0, d1, d2, wet, rho_g, vel_ang, vel_lin, u, rho, cd, cf, lin):
    """Contributions of one sub-triangle: (buoyancy force, its moment about the origin, drag force,
    its moment, submerged-volume integral) packed for accumulation."""
    an = 0.5 * (x1 - x0).cross(x2 - x0)  # area times outward normal
    A = an.norm()
    out = vec12(0.0)
    vol = 0.0
    if A > 1e-14:
        n = an / A
        xc = (x0 + x1 + x2) / 3.0
        Fb = vec3(0.0)
        Mb = vec3(0.0)
        if wet:
            dsum = d0 + d1 + d2
            Fb = -rho_g * A * dsum / 3.0 * n
            # integral of depth * x over the triangle: A/12 (sum d_i x_i + sum d_i * sum x_i)
            px = A / 12.0 * (d0 * x0 + d1 * x1 + d2 * x2 + dsum * (x0 + x1 + x2))
            Mb = -rho_g * px.cross(n)
            vol = -A * dsum / 3.0 * n[2]
        Fd = func_drag(xc, A, n, vel_ang, vel_lin, u, rho, cd, cf, lin)
        Md = xc.cross(Fd)
        out = vec12(Fb[0], Fb[1], Fb[2], Mb[0], Mb[1], Mb[2], Fd[0], Fd[1], Fd[2], Md[0], Md[1], Md[2])
    return out, vol


@ti.func
def func_waterline(xa, xb, da, db):
    """Point on segment ab where the depth crosses zero (da and db of opposite signs)."""
    t = da / (da - db)
    return xa + t * (xb - xa)


@ti.func
def func_fluid(w, h, body_i: ti.template(), body_f: ti.template(), world_f: ti.template(), xpos: ti.template(),
               xmat: ti.template(), xipos: ti.template(), cvel: ti.template(), tri: ti.template(),
               body_tri: ti.template(), fluid_f: ti.template(), xfrc_fluid: ti.template(), subvol: ti.template(),
               wet: ti.template()):
    """xfrc_fluid[w, b] <- fluid force and torque about each body's centre of mass; subvol <- the
    submerged volume of each body; wet[w, t] <- 1 where triangle t is at least partly under water."""
    level = fluid_f[w, FL_LEVEL]
    rho_w = fluid_f[w, FL_RHO]
    rho_g = rho_w * ti.max(-world_f[w, WP_GRAVITY + 2], 0.0) * fluid_f[w, FL_BUOY]
    u = vec3(fluid_f[w, FL_CURRENT], fluid_f[w, FL_CURRENT + 1], fluid_f[w, FL_CURRENT + 2])
    cd, cf, lin = fluid_f[w, FL_CD], fluid_f[w, FL_CF], fluid_f[w, FL_LIN]
    rho_a, cda, cfa = fluid_f[w, FL_AIR_RHO], fluid_f[w, FL_AIR_CD], fluid_f[w, FL_AIR_CF]
    store_wet = wet.shape[1] == tri.shape[0]
    for b in range(1, body_i.shape[0]):
        adr = body_tri[b, 0]
        R = xmat[w, b]
        o = xpos[w, b]
        om = vec3(cvel[w, b][0], cvel[w, b][1], cvel[w, b][2])
        v0 = vec3(cvel[w, b][3], cvel[w, b][4], cvel[w, b][5])
        acc_w = vec12(0.0)  # buoyancy F, M and water drag F, M (moments about the origin)
        acc_a = vec12(0.0)  # air drag in the last six
        vol = 0.0
        for t in range(adr, adr + body_tri[b, 1]):
            xs = ti.Matrix.zero(float, 3, 3)
            ds = vec3(0.0)
            nwet = 0
            for k in ti.static(range(3)):
                x = o + R @ vec3(tri[t, 3 * k], tri[t, 3 * k + 1], tri[t, 3 * k + 2])
                for c in ti.static(range(3)):
                    xs[k, c] = x[c]
                ds[k] = level - x[2]
                if ds[k] > 0:
                    nwet += 1
            if store_wet:
                wet[w, t] = 1 if nwet > 0 else 0
            if nwet == 3 or nwet == 0:
                x0 = vec3(xs[0, 0], xs[0, 1], xs[0, 2])
                x1 = vec3(xs[1, 0], xs[1, 1], xs[1, 2])
                x2 = vec3(xs[2, 0], xs[2, 1], xs[2, 2])
                if nwet == 3:
                    c, dv = func_patch(x0, x1, x2, ds[0], ds[1], ds[2], True, rho_g, om, v0, u, rho_w, cd, cf, lin)
                    acc_w += c
                    vol += dv
                else:
                    c, dv = func_patch(x0, x1, x2, 0.0, 0.0, 0.0, False, rho_g, om, v0, vec3(0.0), rho_a, cda,
                                       cfa, 0.0)
                    acc_a += c
            else:
                # rotate (cyclically, keeping the winding) so that vertex 0 is the odd one out
                i0 = 0
                for k in ti.static(range(3)):
                    if (ds[k] > 0) == (nwet == 1):
                        i0 = k
                ia = i0
                ib = (i0 + 1) % 3
                ic = (i0 + 2) % 3
                xa = vec3(xs[ia, 0], xs[ia, 1], xs[ia, 2])
                xb = vec3(xs[ib, 0], xs[ib, 1], xs[ib, 2])
                xc = vec3(xs[ic, 0], xs[ic, 1], xs[ic, 2])
                da, db, dc = ds[ia], ds[ib], ds[ic]
                pab = func_waterline(xa, xb, da, db)
                pac = func_waterline(xa, xc, da, dc)
                # the lone vertex a's corner (a, pab, pac) and the quad (pab, b, c, pac); the corner is
                # wet when a is the only wet vertex, the quad when a is the only dry one
                u1, r1, cd1, cf1, l1 = vec3(0.0), rho_a, cda, cfa, 0.0
                u2, r2, cd2, cf2, l2 = vec3(0.0), rho_a, cda, cfa, 0.0
                if nwet == 1:
                    u1, r1, cd1, cf1, l1 = u, rho_w, cd, cf, lin
                else:
                    u2, r2, cd2, cf2, l2 = u, rho_w, cd, cf, lin
                c1, v1 = func_patch(xa, pab, pac, ti.max(da, 0.0), 0.0, 0.0, nwet == 1, rho_g, om, v0,
                                    u1, r1, cd1, cf1, l1)
                c2, v2 = func_patch(pab, xb, xc, 0.0, ti.max(db, 0.0), ti.max(dc, 0.0), nwet == 2, rho_g, om, v0,
                                    u2, r2, cd2, cf2, l2)
                c3, v3 = func_patch(pab, xc, pac, 0.0, ti.max(dc, 0.0), 0.0, nwet == 2, rho_g, om, v0,
                                    u2, r2, cd2, cf2, l2)
                if nwet == 1:
                    acc_w += c1
                    acc_a += c2 + c3
                    vol += v1
                else:
                    acc_a += c1
                    acc_w += c2 + c3
                    vol += v2 + v3
        # about the centre of mass, with the drag cap
        cm = xipos[w, b]
        ms = world_f[w, WP_MASS]
        m = body_f[b, BF_MASS] * ms
        Ib = mat3(0.0)
        for r in ti.static(range(3)):
            for c in ti.static(range(3)):
                Ib[r, c] = body_f[b, BF_INERTIA + 3 * r + c] * ms
        Ic = R @ Ib @ R.transpose()
        vcm = v0 + om.cross(cm)
        Fb = vec3(acc_w[0], acc_w[1], acc_w[2])
        Tb = vec3(acc_w[3], acc_w[4], acc_w[5]) - cm.cross(Fb)
        Fw, Tw = func_capped(vec3(acc_w[6], acc_w[7], acc_w[8]), vec3(acc_w[9], acc_w[10], acc_w[11]), cm,
                             vcm - u, om, m, Ic, h)
        Fa, Ta = func_capped(vec3(acc_a[6], acc_a[7], acc_a[8]), vec3(acc_a[9], acc_a[10], acc_a[11]), cm, vcm,
                             om, m, Ic, h)
        F = Fb + Fw + Fa
        T = Tb + Tw + Ta
        for k in ti.static(range(3)):
            xfrc_fluid[w, b, k] = F[k]
            xfrc_fluid[w, b, 3 + k] = T[k]
        subvol[w, b] = vol


@ti.func
def func_capped(F, M, cm, vrel, om, m, Ic, h):
    """Drag force F (moment M about the origin) as force and torque about the centre of mass,
    scaled so that one step's impulse cannot reverse the velocity relative to the fluid."""
    T = M - cm.cross(F)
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
