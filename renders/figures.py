"""Publication figures (matplotlib, PNG and PDF) from recordings and run logs.

The report's figures: torso tilt per step during stand-up (fig. 15), top-view trajectories to
several lights (fig. 16), following a moving light (figs. 17, 19), the CPG outputs over time when
the light is on the right (figs. 18, 20); plus fitness curves and a gait (footfall) diagram.
"""

from __future__ import annotations

import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from dog.controller import IN_FEET, IN_LIGHT, IN_TILT  # noqa: E402

LEG_NAMES = ("LF", "RF", "LH", "RH")
STYLE = {"figure.dpi": 150, "font.size": 9, "axes.spines.top": False, "axes.spines.right": False,
         "axes.grid": True, "grid.alpha": 0.3, "savefig.bbox": "tight"}


def _save(fig, out_dir, name):
    paths = []
    for ext in ("png", "pdf"):
        p = os.path.join(out_dir, f"{name}.{ext}")
        tmp = f"{p}.tmp{os.getpid()}.{ext}"
        try:
            fig.savefig(tmp)
            os.replace(tmp, p)
        except BaseException:
            plt.close(fig)
            if os.path.exists(tmp):
                os.remove(tmp)
            raise
        paths.append(p)
    plt.close(fig)
    return paths


def fig_tilt(rec, out_dir):
    """sin theta_x and sin theta_z (eq. 9) per control step; the stood threshold on their sum."""
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(4.5, 2.6))
        s = rec["sensors"]
        steps = np.arange(len(s))
        ax.plot(steps, s[:, IN_TILT], label=r"$\sin\theta_x$")
        ax.plot(steps, s[:, IN_TILT + 1], label=r"$\sin\theta_z$")
        ax.plot(steps, s[:, IN_TILT] + s[:, IN_TILT + 1], "k", lw=0.8, label="sum")
        ax.axhline(1.8, color="r", ls="--", lw=0.8, label="stood (eq. 9)")
        ax.set_xlabel("control step")
        ax.set_ylabel("tilt")
        ax.legend(fontsize=7, ncol=2)
        return _save(fig, out_dir, "tilt")


def fig_tilts(recs, out_dir, name="tilts"):
    """Eq. 9's tilt sum per control step of every episode, one colour each, and the stood threshold."""
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(5, 2.6))
        for k, rec in enumerate(recs):
            s = rec["sensors"]
            ax.plot(rec["t"], s[:, IN_TILT] + s[:, IN_TILT + 1], color=f"C{k % 10}", lw=0.8)
        ax.axhline(1.8, color="r", ls="--", lw=0.8, label="stood (eq. 9)")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(r"$\sin\theta_x + \sin\theta_z$")
        ax.legend(fontsize=7)
        return _save(fig, out_dir, name)


def fig_trajectories(recs, out_dir, name="trajectories"):
    """Top view of the torso's path and the light's, one colour per episode."""
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(4, 4))
        for k, rec in enumerate(recs):
            c = f"C{k % 10}"
            p = rec["body_pos"][:, 1]
            ax.plot(p[:, 0], p[:, 1], color=c, lw=1.2)
            ax.plot(p[0, 0], p[0, 1], "o", color=c, ms=3)
            lp = rec["light_pos"]
            moving = np.ptp(lp[:, :2], axis=0).max() > 1e-6
            ax.plot(lp[:, 0], lp[:, 1], ":" if moving else "*", color=c, ms=9, lw=1)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        return _save(fig, out_dir, name)


def fig_flight(recs, out_dir, name="flight"):
    """A flying creature's paths: the top view (start dot, goal star) and the height over time (the
    goal's height dotted), one colour per episode."""
    with plt.rc_context(STYLE):
        fig, (ax, az) = plt.subplots(1, 2, figsize=(8, 3.6))
        for k, rec in enumerate(recs):
            c = f"C{k % 10}"
            p, g = rec["body_pos"][:, 1], rec["light_pos"][-1]
            ax.plot(p[:, 0], p[:, 1], color=c, lw=1.2)
            ax.plot(p[0, 0], p[0, 1], "o", color=c, ms=3)
            ax.plot(g[0], g[1], "*", color=c, ms=10)
            az.plot(rec["t"], p[:, 2], color=c, lw=1.2)
            az.axhline(g[2], color=c, ls=":", lw=1)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        az.set_xlabel("time (s)")
        az.set_ylabel("height (m)")
        fig.tight_layout()
        return _save(fig, out_dir, name)


def _top_view(ax, recs, walls, bodies=slice(1, 2)):
    """The top view of ground creatures: the walls' footprints ``walls`` (k, 4: x_min, y_min, x_max,
    y_max), then per episode (one colour each) the paths of its ``bodies`` with their start dots, and
    the goal as a star."""
    from matplotlib.patches import Rectangle

    for x0, y0, x1, y1 in walls:
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="0.6", lw=0))
    for k, rec in enumerate(recs):
        c, p, g = f"C{k % 10}", rec["body_pos"][:, bodies, :2], rec["light_pos"][-1]
        thin = p.shape[1] > 1
        for j in range(p.shape[1]):
            ax.plot(p[:, j, 0], p[:, j, 1], color=c, lw=0.7 if thin else 1.2)
            ax.plot(p[0, j, 0], p[0, j, 1], "o", color=c, ms=2 if thin else 3)
        ax.plot(g[0], g[1], "*", color=c, ms=10)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def fig_drive(recs, walls, out_dir, name="drive"):
    """A ground vehicle's paths in its room: the top view with the walls' footprints ``walls`` (k, 4:
    x_min, y_min, x_max, y_max), start dot and goal star, and the speed over time against each
    episode's limit (dotted, where its ``rec["start"]`` gives a ``speed_limit``), one colour per episode."""
    with plt.rc_context(STYLE):
        fig, (ax, av) = plt.subplots(1, 2, figsize=(8, 3.6))
        _top_view(ax, recs, walls)
        for k, rec in enumerate(recs):
            p, t = rec["body_pos"][:, 1], rec["t"]
            speed = np.linalg.norm(np.diff(p[:, :2], axis=0), axis=1) / np.diff(t)
            av.plot(t[1:], speed, color=f"C{k % 10}", lw=1.0)
            if "speed_limit" in rec.get("start", {}):
                av.axhline(rec["start"]["speed_limit"], color=f"C{k % 10}", ls=":", lw=1)
        av.set_xlabel("time (s)")
        av.set_ylabel("speed (m/s)")
        fig.tight_layout()
        return _save(fig, out_dir, name)


def fig_swarm(recs, walls, out_dir, name="swarm"):
    """A swarm's paths: the top view with the walls' footprints ``walls`` (k, 4: x_min, y_min, x_max,
    y_max), every body's path after the world's (one colour per episode, start dots, the goal a
    star), and the farthest body's distance to the goal over time, one line per episode."""
    with plt.rc_context(STYLE):
        fig, (ax, ad) = plt.subplots(1, 2, figsize=(8, 3.6))
        _top_view(ax, recs, walls, bodies=slice(1, None))
        for k, rec in enumerate(recs):
            p, g = rec["body_pos"][:, 1:, :2], rec["light_pos"][-1]
            ad.plot(rec["t"], np.linalg.norm(p - g[:2], axis=-1).max(axis=1), color=f"C{k % 10}", lw=1.0)
        ad.set_xlabel("time (s)")
        ad.set_ylabel("farthest from the goal (m)")
        fig.tight_layout()
        return _save(fig, out_dir, name)


def light_on_the_right(recs):
    """The recording whose light starts farthest to the dog's right (figures 18 and 20)."""
    return min(recs, key=lambda r: r["sensors"][0, IN_LIGHT + 2])  # sin(bearing) < 0: to the right


def fig_cpg(rec, out_dir, name="cpg"):
    """The oscillators' x (the hip and shoulder swing) over time, legs LF RF LH RH, with the bearing
    of the light (positive left) above: when the light is on the right the right legs' amplitudes
    differ from the left legs' while the dog turns (the report's figures 18 and 20)."""
    with plt.rc_context(STYLE):
        fig, (ab, ax) = plt.subplots(2, 1, figsize=(5, 3.4), sharex=True, height_ratios=(1, 2.5))
        s = rec["sensors"]
        ab.plot(rec["t"], np.rad2deg(np.arctan2(s[:, IN_LIGHT + 2], s[:, IN_LIGHT + 1])), color="k", lw=1)
        ab.set_ylabel("light (deg)")
        for i, leg in enumerate(LEG_NAMES):
            ax.plot(rec["t"], rec["cpg"][:, i], label=leg, lw=1)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("CPG x (rad)")
        ax.legend(fontsize=7, ncol=4)
        return _save(fig, out_dir, name)


def fig_gait(rec, out_dir):
    """Footfall diagram: a bar where each paw touches the ground."""
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(5, 1.8))
        t = rec["t"]
        dt = np.median(np.diff(t)) if len(t) > 1 else 0.02
        for i in range(len(LEG_NAMES)):
            on = rec["sensors"][:, IN_FEET + i] > 0.5
            runs = np.flatnonzero(np.diff(np.concatenate([[0], on.astype(int), [0]])))
            ax.broken_barh([(t[a], (b - a) * dt) for a, b in zip(runs[::2], runs[1::2])], (i - 0.4, 0.8), color="k")
        ax.set_yticks(range(4), LEG_NAMES)
        ax.set_xlabel("time (s)")
        ax.grid(False)
        return _save(fig, out_dir, "gait")


def fig_fitness(log_path, out_dir):
    """Best and mean fitness per generation from a run's log.jsonl (minimisation form)."""
    with open(log_path) as f:
        log = [json.loads(line) for line in f if line.strip()]
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(4.5, 2.6))
        g = [m["generation"] for m in log]
        ax.plot(g, [m["best"] for m in log], label="best so far")
        ax.plot(g, [m["mean"] for m in log], label="generation mean")
        ax.set_xlabel("generation")
        ax.set_ylabel("fitness (minimised)")
        ax.legend(fontsize=7)
        return _save(fig, out_dir, "fitness")


def fig_filmstrip(rec, out_dir, n_poses: int = 8, name="filmstrip", size=(320, 260)):
    """The report's figure 14: the dog's poses at ``n_poses`` evenly spaced times of a recording, side
    by side in one image (each panel from the same side camera, aimed at the torso at that time, its
    time under it), PNG and PDF."""
    from tiphys.rotations import quat_to_mat

    from .video import Renderer

    t = rec["t"]
    frames = np.linspace(0, len(t) - 1, n_poses).round().astype(int)
    renderer = Renderer(rec["model"], *size)
    panels = []
    for i in frames:
        xpos = rec["body_pos"][i][None]
        xmat = np.array([[quat_to_mat(q) for q in rec["body_quat"][i]]])
        target = rec["body_pos"][i, 1] * np.array([1.0, 1.0, 0.5])  # the torso, seen from the side, close
        eye = target + np.array([-0.25, -0.8, 0.3])
        panels.append(renderer.frame(xpos, xmat, eye, target, water_level=rec.get("water_level")))
    with plt.rc_context({**STYLE, "axes.grid": False}):
        fig, axes = plt.subplots(1, n_poses, figsize=(1.6 * n_poses, 1.6 * size[1] / size[0] + 0.4))
        for ax, img, i in zip(np.atleast_1d(axes), panels, frames):
            ax.imshow(img[..., ::-1])  # the renderer draws BGR, as OpenCV writes it
            ax.set_xticks([])
            ax.set_yticks([])
            for s in ax.spines.values():
                s.set_visible(False)
            ax.set_xlabel(f"{t[i]:.1f} s")
        fig.suptitle(f"{rec['task']}: the poses over time (the report's figure 14)")
        return _save(fig, out_dir, name)
