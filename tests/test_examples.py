"""The scripts in examples/ run at toy size and give physically sensible results."""

import os
import subprocess
import sys

import numpy as np
import pytest

from dog.controller import ControllerSpec, neutral_genome

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _run(*args):
    r = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=600,
                       env={**os.environ, "PYTHONPATH": ROOT})
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


@pytest.fixture(scope="module")
def behaviours(tmp_path_factory):
    d = tmp_path_factory.mktemp("b")
    spec = ControllerSpec(hidden=(4,))
    for task in ("walk", "swim"):
        np.savez(d / f"{task}.npz", genome=neutral_genome(spec), task=task, hidden=np.asarray(spec.hidden))
    return d


def test_custom_scene_video(tmp_path):
    """The pendulum strikes the box: the video has 30 fps x 1 s frames and the box is pushed."""
    out = _run("examples/custom_scene_video.py", "--out", str(tmp_path / "p.mp4"), "--seconds", "1.5",
               "--size", "320x180")
    import cv2

    assert int(cv2.VideoCapture(str(tmp_path / "p.mp4")).get(cv2.CAP_PROP_FRAME_COUNT)) == 45
    assert float(out.split("moved ")[1].split(" m")[0]) > 0.01


def test_water_density_example(behaviours):
    """Denser water floats the dog higher: the head is out of the water more often."""
    out = _run("examples/water_density.py", str(behaviours / "swim.npz"), "--densities", "1000,1100")
    afloat = [float(line.split("afloat ")[1].split(",")[0]) for line in out.splitlines() if "density" in line]
    assert len(afloat) == 2 and afloat[1] > afloat[0]


def test_ablation_grid_example(behaviours, tmp_path):
    """The grid has four cells and writes its table."""
    out = _run("examples/ablation_grid.py", str(behaviours / "walk.npz"), "--out", str(tmp_path), "--seeds", "1")
    assert len([line for line in out.splitlines() if "success" in line]) == 4
    assert (tmp_path / "ablation.md").exists()


def test_figure_from_recording(behaviours, tmp_path):
    """A recording written by dogevo replay makes the figure."""
    rec = tmp_path / "r.npz"
    _run("-m", "evolution.cli", "replay", str(behaviours / "walk.npz"), "--record", str(rec))
    _run("examples/figure_from_recording.py", str(rec), "--out", str(tmp_path / "f.png"))
    assert (tmp_path / "f.png").stat().st_size > 5000
