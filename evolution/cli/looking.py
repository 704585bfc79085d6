"""Commands that run and show behaviours: eval, replay, compose, show, figures."""


from __future__ import annotations

import json
import os
import sys
import time

from .common import (
    load_behaviour_arg,
    measured,
    outcome_summary,
    parse_light,
    print_rate,
    repeated,
)


def cmd_eval(a) -> int:
    """Run a behaviour (run directory or shipped name) on drawn starts, its task's evaluation conditions or a light."""
    import tiphys
    from dog import light
    from evolution.evaluate import Evaluator
    from evolution.measure import measure_behaviour, physics_options
    from evolution.quiet import stdout_to_stderr
    from evolution.tasks import Condition

    from . import creatures

    if creatures.is_creature_run(a.what):
        return creatures.evaluate(a)
    with stdout_to_stderr():
        tiphys.init(a.arch)
    task, spec, genome = load_behaviour_arg(a.what)
    if a.starts is not None:
        return measured(a, lambda **kw: {**measure_behaviour((task, spec, genome), engine=a.engine, **kw),
                                          "what": a.what})
    if a.engine != "tiphys":
        raise ValueError("--engine mujoco measures on drawn starts: give --starts N")
    conds = task.evaluate
    if a.light:
        x, y = parse_light(a.light)
        conds = (Condition(task.evaluate[0].posture, 0.0, tuple(light.fixed(x, y))),)
    out = Evaluator(task, 1, spec, conditions=repeated(conds, a.repeats),
                    worlds_options=physics_options(a.physics)).outcomes(genome[None])
    agg = outcome_summary(task.name, out, task.duration_s, len(conds))
    if a.json:
        print(json.dumps(agg))
    else:
        print_rate(task.name, agg, len(out))
        for i, o in enumerate(out):
            print(f"  {i}: success={o['success']} fell={o['fell']} final_distance={o['final_distance']:.2f} m "
                  f"distance={o['distance']:.2f} m heading_change={o['heading_change_deg']:.0f} deg "
                  f"stood={o['stood']} afloat={o['afloat']:.2f}")
    return 0


def cmd_replay(a) -> int:
    """Replay a behaviour on its first evaluation condition (or a light you place): video and/or recording."""
    import tiphys
    from dog import light
    from evolution.quiet import stdout_to_stderr
    from evolution.replay import record, record_worlds
    from evolution.tasks import Condition
    from renders.recording import save_recording
    from renders.video import write_video

    from . import creatures

    if creatures.is_creature_run(a.what):
        return creatures.replay(a)
    if not a.video and not a.record and not a.rerun:
        raise ValueError("replay: give --video FILE.webm, --record FILE.npz and/or --rerun FILE.rrd")
    with stdout_to_stderr():
        tiphys.init(a.arch)
    task, spec, genome = load_behaviour_arg(a.what)
    cond = task.evaluate[0]
    if a.light:
        x, y = parse_light(a.light)
        cond = Condition(cond.posture, 0.0, tuple(light.fixed(x, y)))
    if a.grid:
        if not a.video or a.record or a.light or a.rerun:
            raise ValueError("replay --grid: give --video FILE.webm only (no --record, --rerun or --light)")
        recs = record_worlds(task, spec, genome[None], task.evaluate)
        labels = [f"heading {c.yaw_deg:g} deg" + ("" if task.fitness == "F1" else
                                                    f", light at ({c.light[1]:g}, {c.light[2]:g}) m")
                  for c in task.evaluate]
        path = write_video(recs, a.video, camera=a.camera or "follow", title=f"{task.name}: evaluation conditions",
                           labels=labels)
        print(f"wrote {path}")
        return 0
    rec = record(task, spec, genome, cond)
    if a.record:
        save_recording(rec, a.record)
        print(f"wrote {a.record}")
    if a.rerun:
        from renders.rrd import write_rrd

        print(f"wrote {write_rrd(rec, a.rerun, name=f'dogevo {task.name}')} (view it: rerun {a.rerun})")
    if a.video:
        path = write_video(rec, a.video, camera=a.camera or "follow",
                           title=f"{task.name} ({os.path.basename(a.what)})")
        print(f"wrote {path}")
    return 0


def cmd_compose(a) -> int:
    """Run a composition of behaviours (land, water or FILE.toml) on its evaluation conditions or a light."""
    import tiphys
    from dog import light
    from evolution.composition.compose import Composer, load_composition
    from evolution.quiet import stdout_to_stderr
    from evolution.tasks import Condition

    comp = load_composition(a.what)
    with stdout_to_stderr():
        tiphys.init(a.arch)
    if a.starts is not None:
        if a.video or a.figures or a.rerun:
            raise ValueError("compose --starts: measures only (leave out --video, --figures and --rerun)")
        from evolution.measure import measure_composition

        return measured(a, lambda **kw: measure_composition(comp, **kw))
    conds = comp.conditions
    if a.light:
        x, y = parse_light(a.light)
        conds = (Condition(comp.posture, 0.0, tuple(light.fixed(x, y))),)
    from evolution.measure import physics_options

    composer = Composer(comp, repeated(conds, a.repeats), worlds_options=physics_options(a.physics))
    if a.video or a.figures or a.rerun:
        from evolution.replay import collect_worlds

        frames, keep = collect_worlds(composer.ev)
        out = composer.run(on_step=keep)
        recs = frames()
        if a.video:
            from renders.video import write_video

            labels = [" > ".join(b for b, _ in o["behaviours"]) for o in out]
            path = write_video(recs if len(recs) > 1 else recs[0], a.video, title=f"composition {comp.name}",
                               labels=labels)
            print(f"wrote {path}", file=sys.stderr)
        if a.rerun:
            from renders.rrd import write_rrd

            events = [[(t, f"{comp.name}: {b}") for b, t in o["behaviours"]] for o in out]
            print(f"wrote {write_rrd(recs, a.rerun, name=f'dogevo {comp.name}', events=events)}", file=sys.stderr)
        if a.figures:
            from renders import figures as F

            os.makedirs(a.figures, exist_ok=True)
            paths = F.fig_trajectories(recs, a.figures, name=f"{comp.name}-composition-trajectories")
            paths += F.fig_tilts(recs, a.figures, name=f"{comp.name}-composition-tilt")
            print("wrote " + ", ".join(paths), file=sys.stderr)
    else:
        out = composer.run()
    agg = outcome_summary(comp.name, out, comp.duration_s, len(conds))
    if a.json:
        print(json.dumps(agg))
    else:
        print_rate(f"composition {comp.name}", agg, len(out))
        for i, o in enumerate(out):
            seq = " > ".join(f"{b} ({t:g} s)" for b, t in o["behaviours"])
            print(f"  {i}: success={o['success']} final_distance={o['final_distance']:.2f} m fell={o['fell']} "
                  f"afloat={o['afloat']:.2f}  {seq}")
    return 0


SHOW_STARTS = 32  # drawn starts dogevo show measures a behaviour on


def cmd_show(a) -> int:
    """Replay a shipped behaviour (or a run) on its evaluation conditions: video, figures, outcomes in DIR."""
    import tiphys
    from evolution.behaviours import shipped_names
    from evolution.files import atomic_write_text
    from evolution.measure import measure_behaviour
    from evolution.quiet import stdout_to_stderr
    from evolution.replay import record_worlds
    from renders import figures as F
    from renders.html import write_index
    from renders.video import write_video

    what = a.what
    if what is None:
        names = shipped_names()
        what = next((n for n in ("walk-to-light", "walk", "stand-up", "swim") if n in names), None)
        if what is None:
            raise ValueError("show: no behaviour shipped with this installation; give a run directory")
    with stdout_to_stderr():
        tiphys.init(a.arch)
    task, spec, genome = load_behaviour_arg(what)
    os.makedirs(a.out, exist_ok=True)
    t0 = time.perf_counter()
    print(f"{what}: {task.summary}; simulating its {len(task.evaluate)} evaluation conditions ...", file=sys.stderr)
    with stdout_to_stderr():
        recs = record_worlds(task, spec, genome[None], task.evaluate)
    from evolution.evaluate import Evaluator

    out = Evaluator(task, 1, spec, conditions="evaluate").outcomes(genome[None])
    agg = outcome_summary(task.name, out, task.duration_s)
    labels = [f"condition {i + 1}: {'success' if o['success'] else 'failure'}" for i, o in enumerate(out)]
    print(f"measuring on {SHOW_STARTS} drawn starts ...", file=sys.stderr)
    with stdout_to_stderr():
        drawn = measure_behaviour((task, spec, genome), SHOW_STARTS, seed=0)
    agg["drawn_starts"] = {k: drawn[k] for k in ("success_rate", "success_ci", "successes", "starts", "seed")}
    atomic_write_text(os.path.join(a.out, "outcome.json"), json.dumps(agg, indent=1))
    print("rendering the video ...", file=sys.stderr)
    video = write_video(recs, os.path.join(a.out, f"{task.name}.webm"), title=f"{task.name}: evaluation conditions",
                        labels=labels)
    written = F.fig_trajectories(recs, a.out) + F.fig_cpg(F.light_on_the_right(recs), a.out)
    written += F.fig_gait(recs[0], a.out) + (F.fig_tilt(recs[0], a.out) if task.name == "stand-up" else [])
    written += F.fig_filmstrip(recs[0], a.out)
    from evolution.behaviours import behaviour_log

    log = behaviour_log(what)
    if log:
        written += F.fig_fitness(log, a.out)
    pngs = [os.path.relpath(p, a.out) for p in written if p.endswith(".png")]
    lo, hi = drawn["success_ci"]
    rows = [[f"named evaluation condition {i + 1}", "yes" if o["success"] else "no", f"{o['final_distance']:.2f} m",
             "yes" if o["fell"] else "no"] for i, o in enumerate(out)]
    page = write_index(a.out, f"{what}: {task.summary}", [
        {"heading": "The evaluation conditions", "videos": [os.path.relpath(video, a.out)],
         "command": f"dogevo show {what} --out {a.out}"},
        {"heading": "Success", "text": f"On {drawn['starts']} starts drawn from the task's distribution (held-out "
                                       f"stream, seed 0): {drawn['successes']} of {drawn['starts']}, "
                                       f"{100 * drawn['success_rate']:.0f}% (Wilson 95% interval "
                                       f"{100 * lo:.0f}-{100 * hi:.0f}%).",
         "table": {"columns": ["episode", "success", "final distance", "fell"], "rows": rows},
         "command": f"dogevo eval {what} --starts {SHOW_STARTS}"},
        {"heading": "Figures", "images": pngs, "command": f"dogevo figures {what} --out DIR"}])
    print(f"{task.name}: success on {sum(o['success'] for o in out)} of {len(out)} evaluation conditions, "
          f"{100 * drawn['success_rate']:.0f}% of {drawn['starts']} drawn starts ({time.perf_counter() - t0:.0f} s)")
    print(f"  page:     {page}")
    print(f"  video:    {video}")
    print(f"  figures:  {', '.join(p for p in written if p.endswith('.png'))} (and .pdf)")
    print(f"  outcomes: {os.path.join(a.out, 'outcome.json')}")
    return 0


def cmd_figures(a) -> int:
    """Write the figures that apply to a behaviour (PNG and PDF): fitness, trajectories, tilt, CPG, gait."""
    import tiphys
    from evolution.quiet import stdout_to_stderr
    from evolution.replay import record
    from renders import figures as F

    from . import creatures

    if creatures.is_creature_run(a.what):
        return creatures.figures(a)
    with stdout_to_stderr():
        tiphys.init(a.arch)
    task, spec, genome = load_behaviour_arg(a.what)
    os.makedirs(a.out, exist_ok=True)
    written = []
    from evolution.behaviours import behaviour_log

    log = behaviour_log(a.what)
    if log:
        written += F.fig_fitness(log, a.out)
    recs = [record(task, spec, genome, c) for c in task.evaluate]
    written += F.fig_trajectories(recs, a.out)
    written += F.fig_cpg(F.light_on_the_right(recs), a.out)
    written += F.fig_gait(recs[0], a.out)
    written += F.fig_filmstrip(recs[0], a.out)
    if task.name == "stand-up":
        written += F.fig_tilt(recs[0], a.out)
    for p in written[::2]:
        print(f"wrote {p} (and .pdf)")
    return 0
