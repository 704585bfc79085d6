"""dogevo: the command line of the dog-evolution laboratory.

Subcommands grow with the project; each is a function registered in ``COMMANDS``.
Bad input gives one line on stderr naming the file and the problem, and exit status 2.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

from renders.camera import MODES

from .engine import cmd_backends, cmd_compile, cmd_cpg, cmd_demo, cmd_export_mjcf, cmd_tasks
from .evolving import cmd_ablate, cmd_arbiter, cmd_evolve, cmd_reproduce, cmd_tune
from .looking import cmd_compose, cmd_eval, cmd_figures, cmd_replay, cmd_show

COMMANDS = {"backends": cmd_backends, "demo": cmd_demo, "eval": cmd_eval, "replay": cmd_replay,
            "figures": cmd_figures, "compose": cmd_compose,
            "reproduce": cmd_reproduce, "ablate": cmd_ablate, "show": cmd_show,
            "export-mjcf": cmd_export_mjcf, "cpg": cmd_cpg, "tasks": cmd_tasks, "evolve": cmd_evolve,
            "arbiter": cmd_arbiter, "tune": cmd_tune, "compile": cmd_compile}


def _measure_options(p) -> None:
    p.add_argument("--starts", type=int, metavar="N",
                   help="N starts drawn from the task's distribution, in one batch: the success rate with its "
                        "Wilson 95%% interval and every start's outcome")
    p.add_argument("--seed", type=int, default=0, help="with --starts: which draw (the held-out stream)")
    p.add_argument("--physics", default="nominal", choices=["nominal", "refined", "coarse"],
                   help="refined: half the timestep and twice the solver iterations; coarse: twice the timestep")
    p.add_argument("--vary", action="append", metavar="NAME=X",
                   help="with --starts: widen (X > 1), narrow or switch off (0) a physical variation: friction, "
                        "mass, motor, density, push, noise, or all (repeatable, or comma-separated)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="dogevo", description="Neuro-evolution of simulated dogs on the tiphys engine.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    d = sub.add_parser("demo", help=cmd_demo.__doc__)
    d.add_argument("--model", help="an MJCF file (default: the report's dog)")
    d.add_argument("--worlds", type=int, default=4, help="worlds simulated at once (ground friction varies)")
    d.add_argument("--seconds", type=float, default=3.0)
    d.add_argument("--drop", type=float, default=0.05, help="start this far above the model's own pose (m)")
    d.add_argument("--amplitude", type=float, default=0.04, help="servo rhythm amplitude (rad)")
    d.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    d.add_argument("--out", help="write the summary as JSON here")
    e = sub.add_parser("export-mjcf", help=cmd_export_mjcf.__doc__)
    e.add_argument("dir", help="output folder (created if missing)")
    e.add_argument("--no-ground", action="store_true", help="leave out the ground plane")
    c = sub.add_parser("cpg", help=cmd_cpg.__doc__)
    c.add_argument("--gait", default="trot", choices=["trot", "pace", "bound", "walk", "gallop"])
    c.add_argument("--duration", type=float, default=10.0, help="seconds")
    c.add_argument("--out", required=True, help="FILE.npz")
    c.add_argument("--dt", type=float, default=0.01, help="control period (s)")
    c.add_argument("--mu", type=float, default=1.0, help="squared amplitude")
    c.add_argument("--omega-stance", type=float, default=2 * np.pi, help="rad/s")
    c.add_argument("--omega-swing", type=float, default=4 * np.pi, help="rad/s")
    c.add_argument("--coupling", type=float, default=None, help="coupling strength (default 1)")
    sub.add_parser("tasks", help=cmd_tasks.__doc__)
    bk = sub.add_parser("backends", help=cmd_backends.__doc__)
    bk.add_argument("--arch", default="gpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    bk.add_argument("--json", action="store_true", help="print one JSON object")
    v = sub.add_parser("evolve", help=cmd_evolve.__doc__)
    v.add_argument("task")
    v.add_argument("--population", type=int)
    v.add_argument("--generations", type=int)
    v.add_argument("--seed", type=int)
    v.add_argument("--arch", choices=["cpu", "gpu", "cuda", "vulkan"])
    v.add_argument("--out", required=True)
    v.add_argument("--config", help="a TOML file of evolution.config.EvolveConfig fields")
    v.add_argument("--resume", action="store_true", help="continue from DIR/checkpoint.npz")
    v.add_argument("--ray", nargs="?", const="", metavar="ADDRESS",
                   help="evaluate on Ray workers: no ADDRESS starts a local cluster, 'auto' joins the running one")
    v.add_argument("--ray-workers", type=int, help="number of Ray actors (default: cluster CPUs / --ray-threads)")
    v.add_argument("--ray-threads", type=int, default=1, help="CPU threads per Ray actor (default 1)")
    v.add_argument("--ray-gpus", type=float, default=0.0, help="GPUs per Ray actor, with --arch gpu (default 0)")
    co = sub.add_parser("compile", help=cmd_compile.__doc__)
    co.add_argument("--medium", nargs="+", default=["land", "water"], choices=["land", "water"])
    co.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    co.add_argument("--precision", default="f32", choices=["f32", "f64"])
    co.add_argument("--threads", type=int, action="append",
                    help="CPU thread count to compile for (repeatable; default: all cores, as evolve; "
                         "1 for Ray workers with --ray-threads 1)")
    co.add_argument("--jobs", type=int, help="processes at once (default: the CPU count)")
    ev = sub.add_parser("eval", help=cmd_eval.__doc__)
    ev.add_argument("what", help="a run directory (with best.npz) or a shipped behaviour's name")
    ev.add_argument("--light", help="X,Y: one light at this place (m, x forward, y left of the start)")
    ev.add_argument("--json", action="store_true", help="print one JSON object")
    ev.add_argument("--repeats", type=int, default=1,
                    help="run each condition N times, the start jitter drawn again each time (robustness)")
    ev.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    ev.add_argument("--engine", default="tiphys", choices=["tiphys", "mujoco"],
                    help="mujoco: the same controller (a numpy reference) drives the exported dog in MuJoCo "
                         "(land tasks, with --starts)")
    _measure_options(ev)
    rp = sub.add_parser("replay", help=cmd_replay.__doc__)
    rp.add_argument("what", help="a run directory (with best.npz) or a shipped behaviour's name")
    rp.add_argument("--video", help="FILE.webm (VP9, browsers play it) or FILE.mp4")
    rp.add_argument("--record", help="FILE.npz: the documented recording (renders/recording.py)")
    rp.add_argument("--rerun", metavar="FILE.rrd", help="a Rerun recording: every body's pose and shape, the light, "
                                                        "CPG, sensors and fitness over time (rerun FILE.rrd)")
    rp.add_argument("--camera", default=None, choices=list(MODES),
                    help="default: follow; a creature its own (wide; close for the helicopter, top for the swarm)")
    rp.add_argument("--light", help="X,Y: one light at this place (m, x forward, y left of the start)")
    rp.add_argument("--grid", action="store_true", help="every evaluation condition, one tile each, in one video")
    rp.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    cp = sub.add_parser("compose", help=cmd_compose.__doc__)
    cp.add_argument("what", help="land, water (shipped) or FILE.toml")
    cp.add_argument("--light", help="X,Y: one light at this place (m, x forward, y left of the start)")
    cp.add_argument("--json", action="store_true", help="print one JSON object")
    cp.add_argument("--repeats", type=int, default=1,
                    help="run each condition N times, the start jitter drawn again each time (robustness)")
    cp.add_argument("--video", help="FILE.webm or FILE.mp4: every condition, one tile each")
    cp.add_argument("--figures", help="DIR: top view of every condition's path and its tilt (eq. 9) over time")
    cp.add_argument("--rerun", metavar="FILE.rrd", help="a Rerun recording of every condition, the switches between "
                                                        "behaviours as events")
    cp.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    _measure_options(cp)
    ar = sub.add_parser("arbiter", help=cmd_arbiter.__doc__)
    ar.add_argument("what", help="land, water (shipped) or FILE.toml, with [[train]] conditions")
    ar.add_argument("--population", type=int, default=16)
    ar.add_argument("--generations", type=int, default=10)
    ar.add_argument("--seed", type=int, default=0)
    ar.add_argument("--sigma0", type=float, default=0.5, help="initial spread of the weights around zero")
    ar.add_argument("--out", required=True)
    ar.add_argument("--resume", action="store_true", help="continue from DIR/checkpoint.npz")
    ar.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    tu = sub.add_parser("tune", help=cmd_tune.__doc__)
    tu.add_argument("what", help="land, water (shipped) or FILE.toml, with [[train]] conditions")
    tu.add_argument("behaviour", help="the name of one of its behaviours (its [behaviours] key)")
    tu.add_argument("--optimizer", choices=["rcga", "cma"],
                    help="rcga (AREX/JGG) or cma (separable CMA-ES); default: the recipe's, else rcga")
    tu.add_argument("--population", type=int, help="default: the composition's [tuned] recipe, else 32")
    tu.add_argument("--generations", type=int, help="default: the recipe's, else 20")
    tu.add_argument("--seed", type=int, help="default: the recipe's, else 0")
    tu.add_argument("--sigma0", type=float, help="initial spread around the start genome (recipe's, else 0.1)")
    tu.add_argument("--stages", type=int, metavar="N",
                    help="run only the recipe's first N stages (default: all; --generations, --seed and "
                         "--sigma0 set the first)")
    tu.add_argument("--start", help="the behaviour to start from (default: the recipe's 'from', else the "
                                    "composition's own)")
    tu.add_argument("--train-starts", type=int, metavar="N",
                    help="train on N starts drawn afresh every generation (default: the recipe's, else the "
                         "composition's [[train]] conditions)")
    tu.add_argument("--validation-starts", type=int, metavar="N",
                    help="choose best.npz among the last generations' bests on N validation starts")
    tu.add_argument("--out", required=True)
    tu.add_argument("--resume", action="store_true", help="continue from DIR/checkpoint.npz")
    tu.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    sh = sub.add_parser("show", help=cmd_show.__doc__)
    sh.add_argument("what", nargs="?", help="a shipped behaviour or a run directory (default: a shipped one)")
    sh.add_argument("--out", default="dogevo-show")
    sh.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    rr = sub.add_parser("reproduce", help=cmd_reproduce.__doc__)
    rr.add_argument("--out", required=True)
    rr.add_argument("--quick", action="store_true", help="toy sizes, in minutes (not results)")
    rr.add_argument("--seed", type=int, default=0)
    rr.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    rr.add_argument("--part", choices=["land", "water"],
                    help="evolve, tune, measure and render only this half (to share the work between two processes "
                         "or machines on the same --out); then run without --part for the report")
    rr.add_argument("--threads", type=int, help="CPU threads (default: all cores)")
    rr.add_argument("--status", action="store_true", help="print where the run in --out stands and exit")
    rr.add_argument("--json", action="store_true", help="with --status: as JSON")
    ab = sub.add_parser("ablate", help=cmd_ablate.__doc__)
    ab.add_argument("what", help="a behaviour (run directory or shipped name); with --evolve also a task name")
    ab.add_argument("--grid", action="append", default=[], help="NAME=V1,V2,... (repeatable); see docs/ablations.md")
    ab.add_argument("--seeds", type=int, default=1, help="K seeds per cell")
    ab.add_argument("--starts", type=int, default=0,
                    help="N starts drawn from the task's distribution per seed (default: its evaluation conditions)")
    ab.add_argument("--evolve", action="store_true", help="evolve afresh under each variant")
    ab.add_argument("--population", type=int, default=32)
    ab.add_argument("--generations", type=int, default=10)
    ab.add_argument("--out", required=True)
    ab.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    fg = sub.add_parser("figures", help=cmd_figures.__doc__)
    fg.add_argument("what", help="a run directory (with best.npz) or a shipped behaviour's name")
    fg.add_argument("--out", required=True)
    fg.add_argument("--arch", default="cpu", choices=["cpu", "gpu", "cuda", "vulkan"])
    return p


RESUMABLE = ("evolve", "arbiter", "tune", "reproduce")  # the commands that take --resume (reproduce: rerun)


def main(argv=None) -> int:
    p = build_parser()
    a = p.parse_args(argv)
    if a.command is None:
        p.print_help()
        return 0
    from evolution.quiet import stdout_to_stderr

    with stdout_to_stderr():  # Taichi's banner must not pollute --json output
        from tiphys import MJCFError, ModelError

    try:
        return COMMANDS[a.command](a)
    except KeyboardInterrupt:
        out = getattr(a, "out", None)
        again = "the same command" if a.command == "reproduce" else "the same command with --resume"
        how = f"; every file in {out} is whole: run {again} to continue" if out and a.command in RESUMABLE else ""
        print(f"dogevo {a.command}: interrupted{how}", file=sys.stderr)
        return 130
    except (MJCFError, ModelError, ValueError, OSError, ImportError, RuntimeError) as e:
        print(f"dogevo {a.command}: error: {e}", file=sys.stderr)
        return 2
    except Exception as e:  # noqa: BLE001 - an internal error: one line, the traceback in a file
        import tempfile
        import traceback

        fd, path = tempfile.mkstemp(prefix=f"dogevo-{a.command}-", suffix=".txt")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            traceback.print_exc(file=f)
        print(f"dogevo {a.command}: internal error ({type(e).__name__}: {e}); the traceback is in {path}",
              file=sys.stderr)
        return 3
