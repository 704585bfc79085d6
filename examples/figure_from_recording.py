"""A paper figure from a recording: torso height and the four oscillators over an episode.

    dogevo replay walk --record walk.npz        # any behaviour: a shipped name or a run directory
    python examples/figure_from_recording.py walk.npz --out walk-figure.png
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from renders.recording import load_recording  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("recording")
    ap.add_argument("--out", default="figure.png")
    a = ap.parse_args(argv)
    rec = load_recording(a.recording)  # t (T,), body_pos (T, nbody, 3), cpg (T, 8), sensors (T, 35), ...
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(5, 3.5), sharex=True)
    top.plot(rec["t"], rec["body_pos"][:, 1, 2] * 100, color="k")
    top.set_ylabel("torso height (cm)")
    for i, leg in enumerate(("LF", "RF", "LH", "RH")):
        bottom.plot(rec["t"], rec["cpg"][:, i], label=leg, lw=1)
    bottom.set_xlabel("time (s)")
    bottom.set_ylabel("CPG x (rad)")
    bottom.legend(ncol=4, fontsize=7)
    fig.suptitle(f"{rec['task']}: one episode", fontsize=9)
    fig.savefig(a.out, dpi=150, bbox_inches="tight")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
