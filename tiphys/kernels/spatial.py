"""Spatial (6-D) algebra and quaternions as Taichi functions.

Spatial vectors are (angular, linear) 6-vectors expressed in the world frame about the world
origin: a motion vector (w, v0) gives every point p the velocity v0 + w x p; a force vector
(n, f) is a force f and a moment n about the origin. A spatial inertia is stored as
(m, h = m c, J = rotational inertia about the origin).
"""

import taichi as ti

vec3 = ti.math.vec3
vec4 = ti.math.vec4
mat3 = ti.math.mat3
vec6 = ti.types.vector(6, float)


@ti.func
def func_sv(a, b):
    return vec6(a[0], a[1], a[2], b[0], b[1], b[2])


@ti.func
def func_ang(s):
    return vec3(s[0], s[1], s[2])


@ti.func
def func_lin(s):
    return vec3(s[3], s[4], s[5])


@ti.func
def func_cross_motion(a, b):
    """a x b for motion vectors (the rate of change of b carried by a motion a)."""
    wa, va, wb, vb = func_ang(a), func_lin(a), func_ang(b), func_lin(b)
    return func_sv(wa.cross(wb), wa.cross(vb) + va.cross(wb))


@ti.func
def func_cross_force(a, f):
    """a x* f: rate of change of a force vector f carried by a motion a."""
    wa, va, n, fl = func_ang(a), func_lin(a), func_ang(f), func_lin(f)
    return func_sv(wa.cross(n) + va.cross(fl), wa.cross(fl))


@ti.func
def func_inertia_mul(m, h, J, s):
    """Spatial inertia (m, h, J) times motion s = momentum (angular about origin, linear)."""
    w, v = func_ang(s), func_lin(s)
    return func_sv(J @ w + h.cross(v), m * v - h.cross(w))


@ti.func
def func_vec3_at(a: ti.template(), i, k):
    return vec3(a[i, k], a[i, k + 1], a[i, k + 2])


@ti.func
def func_vec4_at(a: ti.template(), i, k):
    return vec4(a[i, k], a[i, k + 1], a[i, k + 2], a[i, k + 3])


@ti.func
def func_quat_mul(a, b):
    return vec4(a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0])


@ti.func
def func_quat_normalize(q):
    n = q.norm()
    out = vec4(1.0, 0.0, 0.0, 0.0)
    if n > 1e-12:
        out = q / n
    return out


@ti.func
def func_quat_mat(q):
    w, x, y, z = q[0], q[1], q[2], q[3]
    return mat3([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                 [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                 [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


@ti.func
def func_axis_quat(axis, angle):
    s = ti.sin(0.5 * angle)
    return vec4(ti.cos(0.5 * angle), axis[0] * s, axis[1] * s, axis[2] * s)


@ti.func
def func_quat_integrate(q, omega_local, h):
    """q * exp(omega h / 2): rotate by a body-frame angular velocity for time h."""
    ang = omega_local.norm() * h
    dq = vec4(1.0, 0.0, 0.0, 0.0)
    if ang > 1e-12:
        dq = func_axis_quat(omega_local / omega_local.norm(), ang)
    return func_quat_normalize(func_quat_mul(q, dq))


@ti.func
def func_tangents(n):
    """Two unit vectors orthogonal to the unit vector n and to each other."""
    a = vec3(1.0, 0.0, 0.0)
    if ti.abs(n[0]) > 0.6:
        a = vec3(0.0, 1.0, 0.0)
    t1 = n.cross(a).normalized()
    return t1, n.cross(t1)
