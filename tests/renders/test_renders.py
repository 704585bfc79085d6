"""Renders: frames put bodies where the camera says, videos decode, recordings round-trip."""

import os

import cv2
import numpy as np
import pytest

from dog.build import build_dog
from dog.controller import ControllerSpec
from evolution.replay import record
from evolution.tasks import get_task
from renders.camera import look_at, perspective
from renders.recording import load_recording, save_recording
from renders.video import Renderer, write_video


@pytest.fixture(scope="module")
def short_recording():
    task = get_task("walk-to-light")
    spec = ControllerSpec(hidden=(4,))
    g = np.random.default_rng(0).normal(0, 0.3, spec.genome_length)
    cond = task.evaluate[0]
    rec = record(task, spec, g, cond)
    for k in ("t", "body_pos", "body_quat", "qpos", "cpg", "sensors", "light_pos", "fitness"):
        rec[k] = rec[k][:30]  # 0.6 s is enough
    return rec


def test_a_known_pose_is_drawn_where_the_projection_puts_it():
    """A standing dog seen from the side: the pixel where the camera projects the torso centre shows
    the dog (fur colour, not ground or sky), and a pixel well above the head does not."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = build_dog()
    from tiphys.fk import forward_kinematics

    xpos, xmat = forward_kinematics(model, model.keyframe("stand")["qpos"])
    r = Renderer(model, 320, 240)
    eye, target = np.array([0.1, -1.5, 0.3]), np.array([0.1, 0.0, 0.23])
    img = r.frame(xpos, xmat, eye, target)
    vp = perspective(r.fov, 320 / 240) @ look_at(eye, target)

    def pix(p):
        h = vp @ np.append(p, 1.0)
        return int((h[0] / h[3] + 1) * 160), int((1 - h[1] / h[3]) * 120)

    x, y = pix(xpos[model.body("torso_front")] + [0.06, 0, 0])
    b, g, rr = img[y, x].astype(int)
    assert rr > g > b and rr - b > 40  # fur: brown-orange
    x2, y2 = pix(xpos[model.body("torso_front")] + [0.06, 0, 0.35])
    b2, g2, r2 = img[y2, x2].astype(int)
    assert not (r2 > g2 > b2 and r2 - b2 > 60)


def test_an_overlay_draws_every_dog_where_the_projection_puts_it():
    """Two dogs in one scene, the second 0.6 m to the left: the projection of each torso shows fur,
    and the point between them (nothing there) shows the ground."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = build_dog()
    from tiphys.fk import forward_kinematics

    xpos, xmat = forward_kinematics(model, model.keyframe("stand")["qpos"])
    xpos2 = xpos + [0.0, 0.6, 0.0]
    r = Renderer(model, 320, 240, n_dogs=2)
    eye, target = np.array([0.1, -2.0, 0.6]), np.array([0.1, 0.3, 0.15])
    img = r.frame(np.stack([xpos, xpos2]), np.stack([xmat, xmat]), eye, target)
    vp = perspective(r.fov, 320 / 240) @ look_at(eye, target)

    def fur(p):
        h = vp @ np.append(p, 1.0)
        b, g, rr = img[int((1 - h[1] / h[3]) * 120), int((h[0] / h[3] + 1) * 160)].astype(int)
        return rr > g > b and rr - b > 40

    torso = xpos[model.body("torso_front")] + [0.06, 0, 0]
    assert fur(torso) and fur(torso + [0, 0.6, 0]) and not fur(torso + [0, 0.3, -0.2])
    with pytest.raises(ValueError, match="built for 2"):
        r.frame(xpos, xmat, eye, target)


def test_grid_video_has_one_tile_per_recording(tmp_path, short_recording):
    """Four recordings as a 2x2 grid: the video decodes at the full size with the expected frame
    count, and every tile has content (the dog and the ground, not a flat fill)."""
    path = write_video([short_recording] * 4, str(tmp_path / "g.mp4"), width=320, height=240,
                       labels=["a", "b", "c", "d"])
    cap = cv2.VideoCapture(path)
    ok, f = cap.read()
    n = 1
    while cap.read()[0]:
        n += 1
    assert ok and f.shape == (240, 320, 3) and n in (18, 19)
    for ty in (0, 1):
        for tx in (0, 1):
            assert f[ty * 120:(ty + 1) * 120, tx * 160:(tx + 1) * 160].std() > 10


def test_video_decodes_with_the_expected_frames(tmp_path, short_recording):
    """A video of 0.6 s at 30 fps decodes with OpenCV: 18 or 19 frames of 320x240, with content that
    is not flat and that changes from frame to frame."""
    path = write_video(short_recording, str(tmp_path / "v.mp4"), width=320, height=240)
    cap = cv2.VideoCapture(path)
    frames = []
    while True:
        ok, f = cap.read()
        if not ok:
            break
        frames.append(f.astype(float))
    assert len(frames) in (18, 19)
    assert frames[0].shape == (240, 320, 3)
    assert frames[0].std() > 10
    assert np.abs(frames[-1] - frames[0]).mean() > 0.5


def test_recording_round_trips(tmp_path, short_recording):
    """save_recording then load_recording gives the same arrays and scalars."""
    p = str(tmp_path / "r.npz")
    save_recording(short_recording, p)
    back = load_recording(p)
    for k in ("t", "body_pos", "body_quat", "qpos", "cpg", "sensors", "light_pos", "fitness"):
        np.testing.assert_array_equal(back[k], short_recording[k])
    assert back["task"] == "walk-to-light" and back["water_level"] is None
    assert back["body_pos"].shape == (30, 17, 3)


def test_figures_from_a_recording_and_a_log(tmp_path, short_recording):
    """Every figure function writes a non-empty PNG and PDF from a recording (and fitness from a log)."""
    import json

    from renders import figures as F

    log = tmp_path / "log.jsonl"
    log.write_text("".join(json.dumps({"generation": g, "best": -g, "mean": -g / 2, "evaluations": 8 * g}) + "\n"
                           for g in range(1, 6)))
    paths = (F.fig_tilt(short_recording, str(tmp_path)) + F.fig_trajectories([short_recording], str(tmp_path))
             + F.fig_cpg(short_recording, str(tmp_path)) + F.fig_gait(short_recording, str(tmp_path))
             + F.fig_fitness(str(log), str(tmp_path)) + F.fig_tilts([short_recording] * 2, str(tmp_path)))
    assert len(paths) == 12
    for p in paths:
        assert (tmp_path / p.split("/")[-1]).stat().st_size > 1000
    img = cv2.imread(str(tmp_path / "trajectories.png"))
    assert img is not None and img.std() > 5


def test_a_video_into_a_missing_directory_names_it(tmp_path, short_recording):
    """write_video to a path whose folder does not exist raises an OSError naming that folder, and
    writes nothing."""
    from renders.video import write_video

    with pytest.raises(OSError, match="no such directory"):
        write_video(short_recording, str(tmp_path / "nope" / "x.mp4"), width=160, height=90)
    assert not (tmp_path / "nope").exists()


def test_a_webm_video_is_vp9_and_decodes(tmp_path, short_recording):
    """write_video to a .webm path writes VP9 in WebM (what web browsers play), which decodes back
    to the expected number of frames at the requested size; an unknown extension is refused."""
    from renders.video import write_video

    path = write_video(short_recording, str(tmp_path / "v.webm"), width=320, height=180)
    assert path.endswith(".webm")
    cap = cv2.VideoCapture(path)
    fourcc = int(cap.get(cv2.CAP_PROP_FOURCC)).to_bytes(4, "little").decode(errors="replace")
    n = 0
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        assert frame.shape == (180, 320, 3)
        n += 1
    t = short_recording["t"]
    assert n == int(round((t[-1] - t[0]) * 30)) + 1 and fourcc.upper().startswith("VP9")
    with pytest.raises(ValueError, match="webm"):
        write_video(short_recording, str(tmp_path / "v.mkv"), width=320, height=180)


def test_the_filmstrip_shows_the_poses_side_by_side(tmp_path, short_recording):
    """fig_filmstrip (the report's figure 14) writes a PNG and a PDF, one row of panels: the image is
    several times wider than tall, and the first and last panels differ (the dog moved)."""
    from renders.figures import fig_filmstrip

    paths = fig_filmstrip(short_recording, str(tmp_path), n_poses=4)
    assert [os.path.splitext(p)[1] for p in paths] == [".png", ".pdf"] and all(os.path.getsize(p) > 1000 for p in paths)
    img = cv2.imread(paths[0])
    h, w, _ = img.shape
    assert w > 2.5 * h
    quarter = w // 4
    assert np.abs(img[:, :quarter].astype(int) - img[:, -quarter:].astype(int)).mean() > 1.0


def test_a_failed_video_or_figure_write_leaves_the_old_file_whole(tmp_path, short_recording, monkeypatch):
    """Disk full while a video's frames or a figure are written (the OSError injected into the
    writer): the error reaches the caller, the file written before is byte for byte as it was, and
    no temporary file is left."""
    import renders.figures as F
    from renders.video import write_video

    video = write_video(short_recording, str(tmp_path / "v.mp4"), width=160, height=90)
    figs = F.fig_tilt(short_recording, str(tmp_path))
    before = {p: open(p, "rb").read() for p in [video, *figs]}

    def full(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(cv2.VideoWriter, "write", full)
    with pytest.raises(OSError, match="No space"):
        write_video(short_recording, video, width=160, height=90)
    monkeypatch.setattr(F.plt.Figure, "savefig", full)
    with pytest.raises(OSError, match="No space"):
        F.fig_tilt(short_recording, str(tmp_path))
    assert {p: open(p, "rb").read() for p in before} == before
    assert not [f for f in os.listdir(tmp_path) if ".tmp" in f]


def test_the_overlay_names_the_recordings_target_and_measures_to_it():
    """The overlay's distance line names the recording's target ("light" unless it says otherwise)
    and measures to it horizontally, or in 3-D for a recording marked ``target_3d`` (flying); with
    several ``measured_bodies`` (a swarm's cells) it gives the farthest one's."""
    from renders import video

    class Capture:
        def frame(self, xpos, xmat, eye, target, water_level, light, trail, text):
            self.text = text

    body = np.zeros((1, 2, 3))
    body[0, 1] = (0.0, 0.0, 1.0)
    rec = {"t": np.zeros(1), "body_pos": body, "body_quat": np.tile([1.0, 0, 0, 0], (1, 2, 1)),
           "light_pos": np.array([[3.0, 4.0, 1.0 + 12.0]])}
    cap = Capture()
    video._draw(cap, [rec], 0, "follow", None, "t")
    assert cap.text[-1] == "distance to light 5.00 m"
    video._draw(cap, [{**rec, "target_name": "goal", "target_3d": True}], 0, "follow", None, "t")
    assert cap.text[-1] == "distance to goal 13.00 m"
    swarm = np.zeros((1, 3, 3))
    swarm[0, 2] = (-3.0, -4.0, 0.0)  # 10 m from the light horizontally, body 1 at 5 m
    video._draw(cap, [{**rec, "body_pos": swarm, "body_quat": np.tile([1.0, 0, 0, 0], (1, 3, 1)),
                       "target_name": "goal", "measured_bodies": (1, 2)}], 0, "follow", None, "t")
    assert cap.text[-1] == "farthest distance to goal 10.00 m"
