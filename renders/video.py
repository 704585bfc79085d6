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
from tiphys.water import surface_triangles

from .camera import camera_eye_target, look_at, perspective
from .raster import EMPTY, kernel_clear, kernel_raster, kernel_shade, project


class Renderer:
    def __init__(self, model, width: int = 1280, height: int = 720, fov: float = 50.0, resolution: int = 2):
        tiphys.backend.ensure_init()
        self.model, self.width, self.height, self.fov = model, width, height, fov
        tri, tri_body, _, _, tri_geom = surface_triangles(model, resolution, return_geom=True)
        self.tri = tri.reshape(-1, 3, 3)
        self.tri_body = tri_body
        self.colors = np.asarray(model.geom_rgba)[tri_geom, :3].astype(np.float32)
        n = len(self.tri)
        self._buf = ti.ndarray(ti.i64, (height, width))
        self._scr = ti.ndarray(ti.f32, (n, 3, 3))
        self._n = ti.ndarray(ti.f32, (n, 3))
        self._c = ti.ndarray(ti.f32, (n, 3))
        self._c.from_numpy(self.colors)
        self._cam = ti.ndarray(ti.f32, (6,))
        self._ivp = ti.ndarray(ti.f32, (4, 4))
        self._water = ti.ndarray(ti.f32, (6,))
        self._shadow = ti.ndarray(ti.f32, (model.nbody, 3))
        self._img = ti.ndarray(ti.u32, (height, width))

    def world_triangles(self, xpos, xmat):
        """The model's triangles in the world for body poses xpos (nbody, 3), xmat (nbody, 3, 3)."""
        R = xmat[self.tri_body]
        return np.einsum("tij,tkj->tki", R, self.tri) + xpos[self.tri_body][:, None, :]

    def view_projection(self, eye, target):
        return perspective(self.fov, self.width / self.height) @ look_at(eye, target)

    def frame(self, xpos, xmat, eye, target, water_level=None, light=None, trail=None, text=()):
        """One BGR image (height, width, 3) uint8."""
        vp = self.view_projection(eye, target)
        tw = self.world_triangles(xpos, xmat)
        nrm = np.cross(tw[:, 1] - tw[:, 0], tw[:, 2] - tw[:, 0])
        nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
        self._scr.from_numpy(project(tw, vp, self.width, self.height).astype(np.float32))
        self._n.from_numpy(nrm.astype(np.float32))
        kernel_clear(self._buf, EMPTY)
        kernel_raster(self._scr, self._buf)
        self._cam.from_numpy(np.concatenate([eye, [-0.3, 0.4, -1.0]]).astype(np.float32))  # key light
        self._ivp.from_numpy(np.linalg.inv(vp).astype(np.float32))
        w = [0.0, 0.0, 0.18, 0.42, 0.62, 0.45] if water_level is None else [1.0, water_level, 0.18, 0.42, 0.62, 0.45]
        self._water.from_numpy(np.array(w, np.float32))
        sh = np.zeros((self.model.nbody, 3), np.float32)
        if water_level is None:
            sh[1:, :2] = xpos[1:, :2]
            sh[1:, 2] = 0.08  # soft disc shadows under the bodies
            sh[0, :2] = xpos[1:, :2].mean(axis=0)  # row 0 bounds them all, so most pixels skip the loop
            sh[0, 2] = np.max(np.linalg.norm(xpos[1:, :2] - sh[0, :2], axis=1)) + 0.08
        self._shadow.from_numpy(sh)
        kernel_shade(self._buf, self._n, self._c, self._cam, self._ivp, self._water, self._shadow, self._img)
        bgra = self._img.to_numpy().view(np.uint8).reshape(self.height, self.width, 4)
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


def open_writer(path: str, fps: float, size):
    """A cv2.VideoWriter for ``path``: MPEG-4 Part 2, else H.264, else MJPG AVI."""
    for fourcc in ("mp4v", "avc1"):
        w = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*fourcc), fps, size)
        if w.isOpened():
            return w, path, fourcc
    alt = os.path.splitext(path)[0] + ".avi"
    warnings.warn(f"{path}: no MP4 codec in this OpenCV build; writing Motion-JPEG {alt}", stacklevel=2)
    w = cv2.VideoWriter(alt, cv2.VideoWriter_fourcc(*"MJPG"), fps, size)
    if not w.isOpened():
        raise OSError(f"{path}: OpenCV cannot open any video writer here")
    return w, alt, "MJPG"


def write_video(rec: dict, path: str, camera: str = "follow", width: int = 1280, height: int = 720,
                fps: float = 30.0, title: str = "") -> str:
    """Write a recording (see renders.recording) as a video; returns the path written."""
    model = rec["model"]
    renderer = Renderer(model, width, height)
    t = rec["t"]
    root = rec["body_pos"][:, 1]
    n_frames = max(1, int(round((t[-1] - t[0]) * fps)) + 1)
    tmp = path + f".tmp{os.getpid()}" + os.path.splitext(path)[1]
    writer, written, _ = open_writer(tmp, fps, (width, height))
    try:
        for k in range(n_frames):
            i = min(int(np.searchsorted(t, t[0] + k / fps)), len(t) - 1)
            xpos = rec["body_pos"][i]
            xmat = np.array([quat_to_mat(q) for q in rec["body_quat"][i]])
            eye, target = camera_eye_target(camera, root[i], root[0])
            lines = [title, f"t = {t[i]:5.2f} s"]
            if "light_pos" in rec:
                d = np.linalg.norm(rec["light_pos"][i, :2] - root[i, :2])
                lines.append(f"distance to light {d:4.2f} m")
            img = renderer.frame(xpos, xmat, eye, target, rec.get("water_level"),
                                 rec["light_pos"][i] if "light_pos" in rec else None, root[: i + 1], lines)
            writer.write(img)
    finally:
        writer.release()
    final = path if written == tmp else os.path.splitext(path)[0] + ".avi"
    os.replace(written, final)
    return final
