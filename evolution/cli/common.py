"""Helpers the commands share: progress bars, lights from the command line, outcome summaries."""


from __future__ import annotations

import json
from dataclasses import replace

import numpy as np

from evolution.starts import wilson


def generation_bar(total: int, desc: str):
    """A progress bar over generations and the callback that moves it (best, mean, seconds)."""
    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, unit="gen")

    def progress(m):
        bar.n = m["generation"]
        bar.set_postfix(best=f"{m['best']:.4g}", mean=f"{m['mean']:.4g}", s=f"{m['elapsed_s']:.0f}")
        bar.refresh()

    return bar, progress


def parse_light(text: str):
    """X,Y in metres (x forward, y to the left of the start) from --light."""
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"--light {text!r}: expected X,Y in metres") from None
    if not (np.isfinite(x) and np.isfinite(y)):
        raise ValueError(f"--light {text!r}: X and Y must be finite")
    return x, y


def load_behaviour_arg(what: str):
    """(task, ControllerSpec, genome) from a run directory or a shipped behaviour's name."""
    from evolution.behaviours import load_behaviour

    return load_behaviour(what)


def repeated(conds, repeats: int) -> tuple:
    """The conditions, then ``repeats - 1`` more copies of them whose start jitter is drawn again
    (seed + 7919 k): how much a success depends on the exact start (jitter 0: the same run again)."""
    if repeats < 1:
        raise ValueError(f"--repeats must be at least 1, got {repeats}")
    return tuple(replace(c, seed=c.seed + 7919 * k) for k in range(repeats) for c in conds)


def print_rate(what, agg, n_episodes):
    lo, hi = agg["success_ci"]
    print(f"{what}: success {100 * agg['success_rate']:.0f}% of {n_episodes} episode(s) (95% CI "
          f"{100 * lo:.0f}-{100 * hi:.0f}%; --starts N measures on drawn starts)")
    if "repeats" in agg:
        print("  success by condition over", agg["repeats"], "starts each:",
              ", ".join(f"{100 * v:.0f}%" for v in agg["success_by_condition"]))


def outcome_summary(name, out, duration_s, n_conditions=None) -> dict:
    """Means over the episodes; with repeated conditions (``n_conditions`` < len(out)) also each
    condition's success rate over its repeats."""
    keys = ("final_distance", "min_distance", "distance", "forward", "heading_change_deg", "afloat",
            "time_to_stand_s", "stood_fraction")
    agg = {"task": name, "success": all(o["success"] for o in out),
           "success_rate": float(np.mean([o["success"] for o in out])),
           "success_ci": wilson(sum(bool(o["success"]) for o in out), len(out)), "fell": any(o["fell"] for o in out),
           "duration_s": duration_s, "stood": all(o["stood"] for o in out)}
    for k in keys:
        vals = [o[k] for o in out if o[k] is not None]
        agg[k] = float(np.mean(vals)) if vals else None
    n = n_conditions or len(out)
    if n < len(out):
        ok = np.array([o["success"] for o in out], float).reshape(-1, n)
        agg["repeats"] = len(ok)
        agg["success_by_condition"] = [float(v) for v in ok.mean(axis=0)]
    agg["conditions"] = out
    return agg


def print_measured(r) -> None:
    from evolution.starts import fmt_rate

    engine = f", in {r['engine']}" if r.get("engine", "tiphys") != "tiphys" else ""
    print(f"{r['what']}: success {fmt_rate(r)} on starts drawn from its task's distribution "
          f"(seed {r['seed']}, {r['stream']} stream, {r['physics']} physics{engine})")
    for i, o in enumerate(r["outcomes"]):
        st = o["start"]
        seq = "  " + " > ".join(b for b, _ in o["behaviours"]) if "behaviours" in o else ""
        print(f"  {i}: success={o['success']} heading={st['yaw_deg']:.0f} deg light=({st['light'][1]:.2f}, "
              f"{st['light'][2]:.2f}) m final_distance={o['final_distance']:.2f} m fell={o['fell']}{seq}")


def measured(a, run) -> int:
    """--starts N: measure on drawn starts and print (or --json) the rate with its interval."""
    from evolution.measure import parse_vary

    if a.starts < 1:
        raise ValueError(f"--starts must be at least 1, got {a.starts}")
    if a.light or a.repeats != 1:
        raise ValueError("--starts draws the starts itself: leave out --light and --repeats")
    r = run(n_starts=a.starts, seed=a.seed, physics=a.physics, vary=parse_vary(a.vary))
    if a.json:
        print(json.dumps(r))
    else:
        print_measured(r)
    return 0
