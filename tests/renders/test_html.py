"""The offline HTML page (renders.html): opened from its folder in headless Chromium, every video
plays (its duration and first frame load) and every image loads; a screenshot is kept."""

import json
import os
import re
import shutil
import subprocess

import cv2
import numpy as np
import pytest

from renders.html import write_index

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")


def _browse(page, *extra):
    return subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--mute-audio",
                           "--autoplay-policy=no-user-gesture-required", "--virtual-time-budget=20000", *extra,
                           f"file://{page}"], capture_output=True, text=True, timeout=120)


def page_check(page) -> dict:
    """The page's own self-check (every video's state, every image's), as headless Chromium runs it."""
    r = _browse(page, "--dump-dom")
    m = re.search(r'<pre id="selfcheck" hidden="">(.*?)</pre>', r.stdout, re.S)
    assert m and m.group(1), r.stderr[-2000:]
    return json.loads(m.group(1).replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&"))


def _folder(tmp_path):
    for ext, fourcc in ((".webm", "VP90"), (".png", None)):
        path = str(tmp_path / f"clip{ext}")
        if fourcc:
            w = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*fourcc), 30, (160, 120))
            for k in range(45):
                w.write(np.full((120, 160, 3), (5 * k) % 255, np.uint8))
            w.release()
        else:
            cv2.imwrite(path, np.full((60, 80, 3), 200, np.uint8))
    return write_index(str(tmp_path), "a test page", [
        {"heading": "video", "videos": ["clip.webm"], "command": "made by the test"},
        {"heading": "figure", "images": ["clip.png"], "table": {"columns": ["a", "b"], "rows": [[1, "x < y"]]}}])


@pytest.mark.skipif(CHROMIUM is None, reason="no Chromium (.ci/run installs Debian's chromium)")
def test_the_page_plays_its_videos_and_shows_its_images_in_chromium(tmp_path):
    """index.html opened from the folder in headless Chromium: its self-check reports the WebM video
    with a duration of 1.5 s (45 frames at 30 fps, within a frame) and its 160x120 first frame
    loaded, the image loaded, and Chromium's screenshot of the page is a non-empty PNG."""
    page = _folder(tmp_path)
    check = page_check(page)
    (video,) = check["videos"]
    assert video["error"] == 0 and video["ready"] >= 2
    assert abs(video["duration"] - 1.5) < 1 / 30 + 1e-6 and (video["width"], video["height"]) == (160, 120)
    assert [i["ok"] for i in check["images"]] == [True]
    shot = tmp_path / "screenshot.png"
    _browse(page, f"--screenshot={shot}", "--window-size=1000,800")
    assert shot.exists() and os.path.getsize(shot) > 1000


def test_paths_outside_the_folder_are_refused(tmp_path):
    """A page only links into its own folder (it must work when the folder is moved)."""
    with pytest.raises(ValueError, match="not a path inside"):
        write_index(str(tmp_path), "t", [{"videos": ["../elsewhere.webm"]}])
