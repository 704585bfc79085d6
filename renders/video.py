"""Render recorded rollouts to MP4 with OpenCV.

A recording (``renders.recording``) holds per frame the body poses of one world, the light and
what the overlay shows. ``Renderer`` owns the image buffers (allocated once) and draws a frame:
shaded dog, checkered ground with its shadow, translucent water, the light, the torso's trail and
a text overlay. ``write_video(recording, path)`` writes them all.

Codec: OpenCV's pip wheels write MPEG-4 Part 2 (fourcc "mp4v"), which VLC, mpv, QuickTime and most
players open (browsers want H.264, "avc1", tried next when mp4v is missing). If neither can be opened the
video is written as Motion-JPEG AVI next to the requested path, with a warning.
"""

from __future__ import annotations

import os
import warnings

import cv2
import numpy as np
import taichi as ti

import tiphys
from tiphys.rotations import quat_to_mat
from tiphys.runtime import hostmem
from tiphys.water import surface_triangles

from .camera import camera_eye_target, look_at, perspective
from .raster import EMPTY, kernel_clear, kernel_raster, kernel_shade, project

MAX_DOGS = 200  # the depth buffer keys hold 20 bits of triangle index


class Renderer:
    """Draws ``n_dogs`` copies of a model (one population overlaid) into one image; buffers are
    allocated once. ``frame`` takes poses (nbody, ...) for one dog or (n_dogs, nbody, ...)."""

    def __init__(self, model, width: int = 1280, height: int = 720, fov: float = 50.0, resolution: int = 2,
                 n_dogs: int = 1):
        tiphys.runtime.backend.ensure_init()
        if not 1 <= n_dogs <= MAX_DOGS:
            raise ValueError(f"Renderer: n_dogs must be 1 to {MAX_DOGS}, not {n_dogs}")
        self.model, self.width, self.height, self.fov, self.n_dogs = model, width, height, fov, n_dogs
        tri, tri_body, _, _, tri_geom = surface_triangles(model, resolution, return_geom=True, static=True)
        self.tri = tri.reshape(-1, 3, 3)
        self.tri_body = tri_body
        self.colors = np.tile(np.asarray(model.geom_rgba)[tri_geom, :3].astype(np.float32), (n_dogs, 1))
        n = len(self.tri) * n_dogs
        self._buf = hostmem.new(ti.i64, (height, width))
        self._scr = hostmem.new(ti.f32, (n, 3, 3))
        self._n = hostmem.new(ti.f32, (n, 3))
        self._c = hostmem.new(ti.f32, (n, 3))
        hostmem.from_numpy(self._c, self.colors)
        self._cam = hostmem.new(ti.f32, (6,))
        self._ivp = hostmem.new(ti.f32, (4, 4))
        self._water = hostmem.new(ti.f32, (6,))
        self._shadow = hostmem.new(ti.f32, (n_dogs * (model.nbody - 1) + 1, 3))
        self._img = hostmem.new(ti.u32, (height, width))

    def world_triangles(self, xpos, xmat):
        """The model's triangles in the world for body poses xpos (nbody, 3), xmat (nbody, 3, 3), or
        for several dogs (n, nbody, 3), (n, nbody, 3, 3): (n * ntri, 3, 3)."""
        xpos, xmat = np.asarray(xpos), np.asarray(xmat)
        if xpos.ndim == 2:
            xpos, xmat = xpos[None], xmat[None]
        R = xmat[:, self.tri_body]
        tw = np.einsum("ntij,tkj->ntki", R, self.tri) + xpos[:, self.tri_body][:, :, None, :]
        return tw.reshape(-1, 3, 3)

    def view_projection(self, eye, target):
        return perspective(self.fov, self.width / self.height) @ look_at(eye, target)

    def frame(self, xpos, xmat, eye, target, water_level=None, light=None, trail=None, text=()):
        """One BGR image (height, width, 3) uint8."""
        xpos, xmat = np.asarray(xpos), np.asarray(xmat)
        if xpos.ndim == 2:
            xpos, xmat = xpos[None], xmat[None]
        if len(xpos) != self.n_dogs:
            raise ValueError(f"Renderer.frame: {len(xpos)} dogs given, the renderer was built for {self.n_dogs}")
        vp = self.view_projection(eye, target)
        tw = self.world_triangles(xpos, xmat)
        nrm = np.cross(tw[:, 1] - tw[:, 0], tw[:, 2] - tw[:, 0])
        nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
        hostmem.from_numpy(self._scr, project(tw, vp, self.width, self.height).astype(np.float32))
        hostmem.from_numpy(self._n, nrm.astype(np.float32))
        kernel_clear(self._buf, EMPTY)
        kernel_raster(self._scr, self._buf)
        hostmem.from_numpy(self._cam, np.concatenate([eye, [-0.3, 0.4, -1.0]]).astype(np.float32))  # key light
        hostmem.from_numpy(self._ivp, np.linalg.inv(vp).astype(np.float32))
        w = [0.0, 0.0, 0.18, 0.42, 0.62, 0.45] if water_level is None else [1.0, water_level, 0.18, 0.42, 0.62, 0.45]
        hostmem.from_numpy(self._water, np.array(w, np.float32))
        sh = np.zeros(self._shadow.shape, np.float32)
        if water_level is None:
            centres = xpos[:, 1:, :2].reshape(-1, 2)
            sh[1:, :2] = centres
            sh[1:, 2] = 0.08  # soft disc shadows under the bodies
            sh[0, :2] = centres.mean(axis=0)  # row 0 bounds them all, so most pixels skip the loop
            sh[0, 2] = np.max(np.linalg.norm(centres - sh[0, :2], axis=1)) + 0.08
        hostmem.from_numpy(self._shadow, sh)
        kernel_shade(self._buf, self._n, self._c, self._cam, self._ivp, self._water, self._shadow, self._img)
        bgra = hostmem.to_numpy(self._img).view(np.uint8).reshape(self.height, self.width, 4)
        img = cv2.cvtColor(bgra, cv2.COLOR_BGRA2BGR)
        self._overlay(img, vp, light, trail, text)
        return img

    def _to_screen(self, vp, pts):
        pts = np.atleast_2d(pts)
        h = np.concatenate([pts, np.ones((len(pts), 1))], axis=1) @ vp.T
        ok = h[:, 3] > 1e-6
        xy = np.stack([(h[:, 0] / h[:, 3] + 1) * 0.5 * self.width, (1 - h[:, 1] / h[:, 3]) * 0.5 * self.height], 1)
        return xy[ok]

    def _overlay(self, img, vp, light, trail, text):
        if trail is not None and len(trail) > 1:
            xy = self._to_screen(vp, np.asarray(trail)).astype(np.int32)
            cv2.polylines(img, [xy.reshape(-1, 1, 2)], False, (40, 40, 200), 2, cv2.LINE_AA)
        if light is not None:
            for xy in self._to_screen(vp, np.asarray(light, float)):
                cv2.circle(img, (int(xy[0]), int(xy[1])), 12, (80, 230, 255), -1, cv2.LINE_AA)
                cv2.circle(img, (int(xy[0]), int(xy[1])), 20, (80, 230, 255), 2, cv2.LINE_AA)
        for k, line in enumerate(text):
            cv2.putText(img, line, (20, 40 + 32 * k), cv2.FONT_HERSHEY_SIMPLEX, 0.9, (20, 20, 20), 2, cv2.LINE_AA)


# the codecs tried for a file's extension, in order (OpenCV's FFmpeg backend)
CODECS = {".webm": ("VP90", "VP80"), ".mp4": ("mp4v", "avc1"), ".avi": ("MJPG",)}
# VP9's constant quality: 32 keeps the rendered scenes sharp at about 6 MB a minute of 1280x720
# (OpenCV's default, near lossless, wrote 140 MB a minute)
WEBM_CRF = 32


def open_writer(path: str, fps: float, size):
    """A cv2.VideoWriter for ``path``, its codec chosen by the extension: ``.webm`` VP9 (else VP8),
    which every web browser plays; ``.mp4`` MPEG-4 Part 2 (else H.264), else an MJPG AVI beside it;
    ``.avi`` Motion-JPEG. A missing or read-only folder is an OSError that names it (OpenCV itself
    would only fail to open)."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise OSError(f"{path}: no such directory {folder}")
    if not os.access(folder, os.W_OK):
        raise OSError(f"{path}: the directory {folder} is not writable")
    ext = os.path.splitext(path)[1].lower()
    if ext not in CODECS:
        raise ValueError(f"{path}: a video is .webm (VP9), .mp4 (MPEG-4) or .avi (Motion-JPEG)")
    if ext != ".mp4":
        level = cv2.utils.logging.getLogLevel()
        cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)  # FFmpeg's note on WebM's codec tag
        try:
            for fourcc in CODECS[ext]:
                if ext == ".webm" and hasattr(cv2, "VIDEOWRITER_PROP_CRF"):  # OpenCV's default is near lossless
                    w = cv2.VideoWriter(path, cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*fourcc), fps, size,
                                        [cv2.VIDEOWRITER_PROP_CRF, WEBM_CRF])
                else:
                    w = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*fourcc), fps, size)
                if w.isOpened():
                    return w, path, fourcc
        finally:
            cv2.utils.logging.setLogLevel(level)
        raise OSError(f"{path}: this OpenCV build cannot write {ext} ({', '.join(CODECS[ext])})")
    for fourcc in CODECS[".mp4"]:
        w = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*fourcc), fps, size)
        if w.isOpened():
            return w, path, fourcc
    alt = os.path.splitext(path)[0] + ".avi"
    warnings.warn(f"{path}: no MP4 codec in this OpenCV build; writing Motion-JPEG {alt}", stacklevel=2)
    w = cv2.VideoWriter(alt, cv2.VideoWriter_fourcc(*"MJPG"), fps, size)
    if not w.isOpened():
        raise OSError(f"{path}: OpenCV cannot open any video writer here")
    return w, alt, "MJPG"


def write_video(rec, path: str, camera: str = "follow", width: int = 1280, height: int = 720,
                fps: float = 30.0, title: str = "", layout: str = "grid", labels=None) -> str:
    """Write a recording (see renders.recording), or a list of them, as a video; returns the path
    written. Several recordings are drawn as a ``grid`` of tiles (one camera each, e.g. the
    evaluation conditions or the best individuals) or ``overlay``: all dogs in one scene (a
    population on one condition), the camera on their mean position. ``labels``: one per recording."""
    recs = [rec] if isinstance(rec, dict) else list(rec)
    if not recs:
        raise ValueError("write_video: no recordings")
    if layout not in ("grid", "overlay"):
        raise ValueError(f"write_video: layout must be 'grid' or 'overlay', not {layout!r}")
    labels = list(labels) if labels is not None else [""] * len(recs)
    model, t = recs[0]["model"], recs[0]["t"]
    n_frames = max(1, int(round((t[-1] - t[0]) * fps)) + 1)
    if len(recs) == 1 or layout == "overlay":
        cols = rows = 1
        renderer = Renderer(model, width, height, n_dogs=len(recs))
    else:
        cols = int(np.ceil(np.sqrt(len(recs))))
        rows = int(np.ceil(len(recs) / cols))
        renderer = Renderer(model, width // cols, height // rows)
    tmp = path + f".tmp{os.getpid()}" + os.path.splitext(path)[1]
    writer, written, _ = open_writer(tmp, fps, (width, height))
    done = False
    try:
        for k in range(n_frames):
            i = min(int(np.searchsorted(t, t[0] + k / fps)), len(t) - 1)
            if cols * rows == 1:
                img = _draw(renderer, recs, i, camera, [title, f"t = {t[i]:5.2f} s"] if len(recs) > 1
                            else None, title)
            else:
                img = np.full((height, width, 3), 235, np.uint8)  # empty tiles stay light grey
                for j, r in enumerate(recs):
                    tile = _draw(renderer, [r], i, camera, [labels[j], f"t = {t[i]:5.2f} s"], title)
                    y0, x0 = (j // cols) * renderer.height, (j % cols) * renderer.width
                    img[y0:y0 + renderer.height, x0:x0 + renderer.width] = tile
                cv2.putText(img, title, (20, height - 20), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (20, 20, 20), 2,
                            cv2.LINE_AA)
            writer.write(img)
        done = True
    finally:
        writer.release()
        if not done and os.path.exists(written):  # a failed write leaves no half video behind
            os.remove(written)
    final = path if written == tmp else os.path.splitext(path)[0] + ".avi"
    os.replace(written, final)
    return final


def _draw(renderer, recs, i, camera, lines, title):
    """Frame i of one or more recordings in one scene (the camera on their mean root position)."""
    roots = np.array([r["body_pos"][:, 1] for r in recs])  # (n, T, 3)
    subject, start = roots[:, i].mean(axis=0), roots[:, 0].mean(axis=0)
    xpos = np.array([r["body_pos"][i] for r in recs])
    xmat = np.array([[quat_to_mat(q) for q in r["body_quat"][i]] for r in recs])
    eye, target = camera_eye_target(camera, subject, start)
    r0 = recs[0]
    if lines is None:
        lines = [title, f"t = {r0['t'][i]:5.2f} s"]
        if "light_pos" in r0:  # a recording may name its target (a goal) and measure to it in 3-D (flying)
            k = 3 if r0.get("target_3d") else 2
            bodies = list(r0.get("measured_bodies", (1,)))  # the farthest of them (a swarm's cells)
            d = np.linalg.norm(r0["light_pos"][i, None, :k] - r0["body_pos"][i, bodies, :k], axis=-1).max()
            far = "farthest " if len(bodies) > 1 else ""
            lines.append(f"{far}distance to {r0.get('target_name', 'light')} {d:4.2f} m")
    light = r0["light_pos"][i] if "light_pos" in r0 else None
    trail = roots[0, : i + 1] if len(recs) == 1 else None
    return renderer.frame(xpos, xmat, eye, target, r0.get("water_level"), light, trail, lines)
