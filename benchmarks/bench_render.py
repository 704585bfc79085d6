"""Render benchmark: frames per second of one dog at 1280x720 (raster + shade + readback + encode).

Prints JSON with fps for drawing alone and for drawing plus MPEG-4 encoding, and the ratio to real
time at 30 fps.

    python -m benchmarks.bench_render [--frames 60] [--width 1280] [--height 720]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
import warnings

import numpy as np

from evolution.quiet import stdout_to_stderr

with stdout_to_stderr():
    import tiphys


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--width", type=int, default=1280)
    ap.add_argument("--height", type=int, default=720)
    a = ap.parse_args(argv)
    with stdout_to_stderr():
        tiphys.init("cpu")
    from dog.build import build_dog
    from renders.video import Renderer, open_writer
    from tiphys.fk import forward_kinematics

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = build_dog()
    q = model.keyframe("stand")["qpos"].copy()
    r = Renderer(model, a.width, a.height)
    poses = []
    for k in range(a.frames):
        q[0] = 0.01 * k
        poses.append(forward_kinematics(model, q))
    r.frame(*poses[0], np.array([-0.9, -1.3, 0.9]), np.array([0, 0, 0.23]))
    t0 = time.perf_counter()
    imgs = [r.frame(xp, xm, xp[1] + [-0.9, -1.3, 0.7], xp[1]) for xp, xm in poses]
    draw = a.frames / (time.perf_counter() - t0)
    with tempfile.TemporaryDirectory() as d:
        w, _, fourcc = open_writer(os.path.join(d, "b.mp4"), 30.0, (a.width, a.height))
        t0 = time.perf_counter()
        for (xp, xm), _ in zip(poses, imgs):
            w.write(r.frame(xp, xm, xp[1] + [-0.9, -1.3, 0.7], xp[1]))
        w.release()
        total = a.frames / (time.perf_counter() - t0)
    print(json.dumps({"benchmark": "render", "resolution": [a.width, a.height], "triangles": len(r.tri),
                      "draw_fps": round(draw, 1), "draw_and_encode_fps": round(total, 1), "codec": fourcc,
                      "realtime_ratio_at_30fps": round(total / 30.0, 2)}, indent=1))


if __name__ == "__main__":
    main()
