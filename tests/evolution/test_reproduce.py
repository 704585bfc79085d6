"""`dogevo reproduce --quick`: every experiment end to end at toy sizes, and a rerun resumes."""

import json
import os
import subprocess
import sys

import cv2

from evolution.reproduce import EXPERIMENTS

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_reproduce_quick_writes_the_report_videos_and_figures(tmp_path):
    """The quick run evolves all nine behaviours, runs both compositions, and writes report.md with
    one row each, a decodable video per behaviour and composition, and the figures it links, its
    progress bar reaching 100% of the planned work exactly; a second run finds every behaviour
    done, does not evolve again, starts its bar at 100%, and reports the same evolution and tuning
    wall time (the runs' own, summed over stages and resumes)."""
    out = tmp_path / "r"
    cmd = [sys.executable, "-m", "evolution.cli", "reproduce", "--quick", "--out", str(out)]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "reproduce:   0%" in r.stderr and "reproduce: 100%" in r.stderr
    report = (out / "report.md").read_text()
    for e in EXPERIMENTS:
        assert f"| {e.task} | 4 | {len(e.stages)} | {len(e.stages)} |" in report  # one generation per stage
        cap = cv2.VideoCapture(str(out / "videos" / f"{e.task}.mp4"))
        ok, frame = cap.read()
        assert ok and frame.shape == (180, 320, 3)
    for name in ("land", "water"):
        assert f"| {name} |" in report and (out / "videos" / f"compose-{name}.mp4").stat().st_size > 1000
    for line in report.splitlines():
        if line.startswith("!["):
            assert (out / line.split("(")[-1].rstrip(")")).exists()
    first = json.loads((out / "report.json").read_text())
    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert again.returncode == 0 and again.stderr.count("already done") == len(EXPERIMENTS)
    assert "reproduce: 100%" in again.stderr and "reproduce:   0%" not in again.stderr
    # the rerun evolves nothing, and still reports the evolutions' own wall time, not its own
    second = json.loads((out / "report.json").read_text())
    assert second["evolution_and_tuning_s"] == first["evolution_and_tuning_s"] > 0
