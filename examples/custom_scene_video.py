"""A video of a scene of your own: a three-link pendulum built with tiphys.ModelBuilder swings down
and strikes a box on the ground; rendered with the same rasteriser as the dog's videos.

    python examples/custom_scene_video.py --out pendulum.mp4 [--seconds 3]
"""

import argparse

import numpy as np

import tiphys


def build():
    b = tiphys.ModelBuilder(timestep=0.002)
    b.add_ground(friction=0.8)
    parent, pos = 0, (0.0, 0.0, 0.85)
    for k in range(3):  # a chain of capsules hanging from a hinge at 0.85 m
        body = b.add_body(parent, pos=pos, name=f"link{k}")
        b.add_hinge(body, axis=(0, 1, 0), damping=0.01)
        b.add_geom(body, "capsule", size=(0.04, 0.12), pos=(0.0, 0.0, -0.12), density=800, rgba=(0.8, 0.4, 0.2, 1))
        parent, pos = body, (0.0, 0.0, -0.24)
    box = b.add_body(0, pos=(0.25, 0.0, 0.1), name="box")
    b.add_free_joint(box)
    b.add_geom(box, "box", size=(0.1, 0.1, 0.1), density=300, rgba=(0.2, 0.5, 0.8, 1))
    return b.finalize()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="pendulum.mp4")
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--size", default="1280x720")
    a = ap.parse_args(argv)
    tiphys.init("cpu")
    import cv2

    from renders.video import Renderer, open_writer

    model = build()
    sim = tiphys.Simulator(model, n_worlds=1)
    q = sim.qpos()
    q[0, 0] = np.deg2rad(80)  # lift the first link to 80 degrees
    sim.set_qpos(q)
    width, height = (int(v) for v in a.size.split("x"))
    r = Renderer(model, width, height)
    fps, steps = 30, int(round(1 / 30 / model.timestep))
    writer, path, codec = open_writer(a.out, fps, (width, height))
    for k in range(int(a.seconds * fps)):
        img = r.frame(sim.body_pos()[0], sim.body_xmat()[0], eye=(0.3, -2.2, 0.9), target=(0.3, 0.0, 0.45),
                      text=("three-link pendulum and a box", f"t = {k / fps:4.2f} s"))
        writer.write(img)
        sim.step(steps)
    writer.release()
    print(f"wrote {path} ({codec}); the box moved {np.linalg.norm(sim.body_pos()[0, 4, :2] - (0.25, 0)):.2f} m")
    return cv2.VideoCapture(path).get(cv2.CAP_PROP_FRAME_COUNT)


if __name__ == "__main__":
    main()
