"""Success measured as a proportion: a behaviour or a composition on N starts drawn from its task's
distribution (evolution.starts), in one batch, with the Wilson 95% interval and every start's
outcome; under the nominal physics or a refined one (half the timestep, twice the solver
iterations), to show that a behaviour is physics and not an artefact of the solver's settings.

    r = measure_behaviour("walk", n_starts=64, seed=0)      # r["success_rate"], r["success_ci"]
"""

from __future__ import annotations

import numpy as np

from dog.worlds import DOG_SOLVER

from .evaluate import Evaluator
from .starts import draw, nudged, rate

# physics settings a measurement can run under: DogWorlds options
PHYSICS = {
    "nominal": {},
    "refined": {"timestep": 0.001, "sim_options": {"iterations": 2 * DOG_SOLVER["iterations"]}},
    # twice the timestep: whether a behaviour would survive evolution at half the cost
    "coarse": {"timestep": 0.004},
}


def physics_options(name: str) -> dict:
    if name not in PHYSICS:
        raise ValueError(f"unknown physics {name!r}; choose {', '.join(PHYSICS)}")
    return dict(PHYSICS[name])


def parse_vary(specs) -> dict | None:
    """``["friction=0", "push=2"]`` or ``["0"]`` (every variation off) -> width factors for
    starts.Physics.scaled (0 switches a variation off, 2 doubles its range); None: the task's own."""
    if not specs:
        return None
    width = {}
    for spec in specs:
        for part in str(spec).split(","):
            name, eq, val = part.partition("=")
            name, val = (name.strip(), val) if eq else ("all", name)
            try:
                width[name] = float(val)
            except ValueError:
                raise ValueError(f"--vary {spec!r}: expected NAME=FACTOR (or FACTOR for all), e.g. push=0") from None
    return width


def draw_starts(task, n_starts: int, seed: int = 0, stream: str = "test", vary=None, nudge: float = 0.0) -> tuple:
    """The starts of a measurement: ``vary`` a dict of width factors (parse_vary), ``nudge`` a
    rounding-sized change of every joint angle (rad; starts.nudged)."""
    physics = task.starts.physics.scaled(**vary) if vary else None
    conds = draw(task, n_starts, seed=seed, stream=stream, physics=physics)
    return nudged(conds, nudge, seed) if nudge else conds


def describe_start(c) -> dict:
    return {"posture": c.posture, "yaw_deg": round(c.yaw_deg, 3), "light": [round(x, 4) for x in c.light[:7]],
            "friction": round(c.friction, 4), "mass_scale": round(c.mass_scale, 4),
            "motor_strength": round(c.motor_strength, 4), "water_density": round(c.water_density, 2),
            "push": [round(x, 4) for x in c.push], "sensor_noise": round(c.sensor_noise, 5), "seed": c.seed}


KEEP = ("success", "fell", "diverged", "final_distance", "mean_distance", "forward", "heading_change_deg", "afloat",
        "time_to_stand_s", "stood_fraction")


def summary(name: str, outcomes, conds, **about) -> dict:
    """The JSON of a measurement: the rate with its interval, then every start with its outcome."""
    r = rate([o["success"] for o in outcomes])
    per = []
    for c, o in zip(conds, outcomes):
        row = {k: o[k] for k in KEEP if k in o}
        if "behaviours" in o:
            row["behaviours"] = o["behaviours"]
        per.append({"start": describe_start(c), **row})
    return {"what": name, **about, **r, "outcomes": per}


ENGINES = ("tiphys", "mujoco")


def measure_behaviour(what, n_starts: int = 64, seed: int = 0, stream: str = "test", physics: str = "nominal",
                      vary=None, nudge: float = 0.0, engine: str = "tiphys") -> dict:
    """A behaviour (a shipped name, a run directory or a .npz) on ``n_starts`` drawn starts, in
    tiphys (one batch) or, for land tasks, in MuJoCo with the numpy reference of its controller
    (evolution.transfer)."""
    from .behaviours import load_behaviour

    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r}; choose {', '.join(ENGINES)}")
    task, spec, genome = load_behaviour(what) if isinstance(what, str) else what
    conds = draw_starts(task, n_starts, seed, stream, vary, nudge)
    if engine == "mujoco":
        from .transfer import run_mujoco

        out = run_mujoco(task, spec, genome, conds, physics_options(physics))
    else:
        out = Evaluator(task, 1, spec, conditions=conds, worlds_options=physics_options(physics)).outcomes(
            np.asarray(genome)[None])
    return summary(str(what) if isinstance(what, str) else task.name, out, conds, task=task.name, seed=seed,
                   stream=stream, physics=physics, engine=engine, nudge_rad=nudge)


def measure_composition(comp, n_starts: int = 64, seed: int = 0, stream: str = "test", physics: str = "nominal",
                        vary=None, nudge: float = 0.0) -> dict:
    """A composition (compose.Composition) on ``n_starts`` starts drawn from its distribution."""
    from .composition.compose import Composer

    task = comp.task()
    conds = draw_starts(task, n_starts, seed, stream, vary, nudge)
    out = Composer(comp, conds, worlds_options=physics_options(physics)).run()
    return summary(comp.name, out, conds, composition=comp.name, seed=seed, stream=stream, physics=physics,
                   nudge_rad=nudge)
