"""A z-buffered triangle rasteriser as Taichi kernels, on the same backend as the physics.

Each triangle writes ``depth << 20 | triangle`` into a 64-bit buffer with atomic_min, so the
nearest triangle wins regardless of the order threads run in (frames are deterministic); a second
kernel shades every pixel: Lambert with a key light and ambient for the dog, a checkered ground
with a soft shadow under the dog, sky, and a translucent water surface over what is below it.
"""


import numpy as np
import taichi as ti

nd = ti.types.ndarray()
vec3 = ti.math.vec3
EMPTY = (1 << 62)
TRI_BITS = 20


# Pixel kernels loop over rows in parallel and over the pixels of a row serially, with the per-frame
# constants loaded into registers once per row: on the CPU backend a 2-D ndrange pays a division per
# pixel and re-reads small ndarrays per pixel (measured 6x slower for the ray set-up alone).


@ti.kernel
def kernel_clear(buf: nd, empty: ti.i64):
    for i in range(buf.shape[0]):
        for j in range(buf.shape[1]):
            buf[i, j] = empty


@ti.kernel
def kernel_raster(scr: nd, buf: nd):
    """scr (ntri, 3, 3): screen x, y (pixels) and depth in (0, 1) per vertex; 0 depth = behind camera."""
    H, W = buf.shape[0], buf.shape[1]
    for t in range(scr.shape[0]):
        x0, y0, z0 = scr[t, 0, 0], scr[t, 0, 1], scr[t, 0, 2]
        x1, y1, z1 = scr[t, 1, 0], scr[t, 1, 1], scr[t, 1, 2]
        x2, y2, z2 = scr[t, 2, 0], scr[t, 2, 1], scr[t, 2, 2]
        area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        if z0 > 0 and z1 > 0 and z2 > 0 and ti.abs(area) > 1e-9:
            lo_x = ti.max(ti.cast(ti.floor(ti.min(x0, x1, x2)), ti.i32), 0)
            hi_x = ti.min(ti.cast(ti.ceil(ti.max(x0, x1, x2)), ti.i32), W - 1)
            lo_y = ti.max(ti.cast(ti.floor(ti.min(y0, y1, y2)), ti.i32), 0)
            hi_y = ti.min(ti.cast(ti.ceil(ti.max(y0, y1, y2)), ti.i32), H - 1)
            if (hi_x - lo_x) * (hi_y - lo_y) < 400000:
                for py in range(lo_y, hi_y + 1):
                    for px in range(lo_x, hi_x + 1):
                        cx, cy = px + 0.5, py + 0.5
                        w0 = ((x1 - cx) * (y2 - cy) - (x2 - cx) * (y1 - cy)) / area
                        w1 = ((x2 - cx) * (y0 - cy) - (x0 - cx) * (y2 - cy)) / area
                        w2 = 1.0 - w0 - w1
                        if w0 >= 0 and w1 >= 0 and w2 >= 0:
                            z = w0 * z0 + w1 * z1 + w2 * z2
                            key = (ti.cast(z * 1073741823.0, ti.i64) << TRI_BITS) | ti.cast(t, ti.i64)
                            ti.atomic_min(buf[py, px], key)


@ti.kernel
def kernel_shade(buf: nd, tri_n: nd, tri_c: nd, cam: nd, inv_vp: nd, water: nd, shadow: nd, img: nd):
    """img (H, W) uint32 packed BGR (one readback, then a BGRA view). cam: eye (3), light direction
    (3); inv_vp (4, 4) screen->world;
    water: (on, level, r, g, b, alpha); shadow (ns, 3): row 0 a bounding circle (x, y, radius) of all
    shadows, rows 1.. disc centres (x, y, radius) on the ground."""
    H, W = buf.shape[0], buf.shape[1]
    for py in range(H):
        eye = vec3(cam[0], cam[1], cam[2])
        ldir = vec3(cam[3], cam[4], cam[5]).normalized()
        M = ti.Matrix.zero(ti.f32, 4, 4)
        for r in ti.static(range(4)):
            for c in ti.static(range(4)):
                M[r, c] = inv_vp[r, c]
        wat = ti.Vector([water[0], water[1], water[2], water[3], water[4], water[5]])
        sh0 = vec3(shadow[0, 0], shadow[0, 1], shadow[0, 2])
        ny = 1.0 - (py + 0.5) / H * 2.0
        for px in range(W):
            func_shade_pixel(py, px, W, ny, eye, ldir, M, wat, sh0, buf, tri_n, tri_c, shadow, img)


@ti.func
def func_shade_pixel(py, px, W, ny, eye, ldir, M, wat, sh0, buf: ti.template(), tri_n: ti.template(),
                     tri_c: ti.template(), shadow: ti.template(), img: ti.template()):
    """One pixel: the nearest triangle Lambert-shaded, else ground (checker, shadow) or sky; water tints."""
    # the world ray through this pixel
    nx = (px + 0.5) / W * 2.0 - 1.0
    p4 = M @ ti.Vector([nx, ny, 1.0, 1.0])
    far = vec3(p4[0], p4[1], p4[2]) / p4[3]
    ray = (far - eye).normalized()
    col = vec3(0.92, 0.80, 0.62) * (0.55 + 0.45 * ti.max(ray[2], 0.0)) + vec3(0.0, 0.08, 0.25)  # sky
    key = buf[py, px]
    empty = key >= ti.cast(1, ti.i64) << 61
    hit_t = 1e9
    if ray[2] < -1e-6:
        hit_t = -eye[2] / ray[2]
    if not empty:
        t = ti.cast(key & ((1 << TRI_BITS) - 1), ti.i32)
        n = vec3(tri_n[t, 0], tri_n[t, 1], tri_n[t, 2])
        if n.dot(ray) > 0:
            n = -n
        lam = ti.max(n.dot(-ldir), 0.0)
        base = vec3(tri_c[t, 0], tri_c[t, 1], tri_c[t, 2])
        col = base * (0.35 + 0.65 * lam)
        hit_t = -1.0
    elif hit_t < 1e8:
        g = eye + hit_t * ray
        checker = (ti.cast(ti.floor(g[0] * 2.0), ti.i32) + ti.cast(ti.floor(g[1] * 2.0), ti.i32)) & 1
        col = vec3(0.62, 0.64, 0.60) if checker == 0 else vec3(0.74, 0.76, 0.72)
        shade = 1.0
        if (g[0] - sh0[0]) ** 2 + (g[1] - sh0[1]) ** 2 < sh0[2] ** 2:
            for s in range(1, shadow.shape[0]):
                d = ti.sqrt((g[0] - shadow[s, 0]) ** 2 + (g[1] - shadow[s, 1]) ** 2)
                if shadow[s, 2] > 0:
                    shade = ti.min(shade, 0.55 + 0.45 * ti.min(1.0, d / shadow[s, 2]))
        col = col * shade
    if wat[0] > 0.5 and ray[2] != 0:
        # the surface plane z = level between the eye and what it sees tints it
        ts = (wat[1] - eye[2]) / ray[2]
        if ts > 0 and (hit_t < 0 or ts < hit_t) and eye[2] > wat[1]:
            a = wat[5]
            col = col * (1 - a) + a * vec3(wat[2], wat[3], wat[4])
    rgb = ti.cast(ti.min(ti.max(col, 0.0), 1.0) * 255.0, ti.u32)
    img[py, px] = rgb[2] | (rgb[1] << 8) | (rgb[0] << 16)  # little-endian bytes: B, G, R, 0


def project(tri_world: np.ndarray, vp: np.ndarray, width: int, height: int) -> np.ndarray:
    """World triangles (ntri, 3, 3) -> screen coordinates and depth (ntri, 3, 3) for kernel_raster."""
    v = tri_world.reshape(-1, 3)
    h = np.concatenate([v, np.ones((len(v), 1))], axis=1) @ vp.T
    w = h[:, 3:4]
    ok = w[:, 0] > 1e-6
    ndc = h[:, :3] / np.where(ok, w[:, 0], 1.0)[:, None]
    out = np.empty_like(v)
    out[:, 0] = (ndc[:, 0] + 1) * 0.5 * width
    out[:, 1] = (1 - ndc[:, 1]) * 0.5 * height
    out[:, 2] = np.where(ok, np.clip((ndc[:, 2] + 1) * 0.5, 1e-7, 1.0 - 1e-7), 0.0)
    return out.reshape(-1, 3, 3)
