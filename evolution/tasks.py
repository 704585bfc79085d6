"""The report's tasks (docs/report.md) as a registry: environment, start, lights, episode, fitness,
the distribution its starts are drawn from (evolution.starts), named training and (disjoint)
evaluation conditions for figures and videos, and a measurable outcome per task.

Light positions are relative to the dog's start: metres, x forward, y to the left.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from dog import light

from .starts import WATER_PHYSICS, Condition, Lights, Physics, StartDistribution

# Task.success's criteria: key -> what it asks (compositions' TOML criteria are checked against these)
CRITERIA = {
    "stood_at_end": "eqs. 8 and 9 hold at the end", "must_stand": "eqs. 8 and 9 held at some time",
    "max_final_distance": "m from the light at the end", "max_mean_distance": "m from the light on average",
    "min_distance": "m travelled", "min_forward": "m forward", "min_heading_change": "deg turned (signed)",
    "max_abs_heading_change": "deg turned at most", "min_afloat": "fraction of the time with the head up",
    "no_fall": "never fell (after standing, from lying)",
    "min_stood_fraction": "eqs. 8-9 held at least this fraction of the time since first standing "
                          "(walking upright, not rocking or crawling; the shipped walkers: 0.81-1.0)",
}


@dataclass(frozen=True)
class Task:
    name: str
    summary: str
    env: str  # "land" or "water"
    fitness: str  # "F1", "F2" or "F3"
    duration_s: float
    train: tuple
    evaluate: tuple
    control_dt: float = 0.02
    gait: str = "walk"  # land tasks walk; water tasks paddle in a trot (see the registry)
    cpg_feedback: float = 0.0  # the CPG's load feedback (dog/cpg.py), 0 = off: the report's CPG
    criteria: dict = field(default_factory=dict)
    f1_tilt_weight: float = 1.0  # the default of the documented F1 shaping option (fitness.py)
    f3_head_penalty: float = 0.0  # the default of the documented F3 shaping option (fitness.py)
    starts: StartDistribution = field(default_factory=StartDistribution)  # what drawn starts are (starts.py)

    def success(self, m: dict) -> bool:
        """Whether one episode's outcome metrics (see evaluate.outcome) meet this task's criteria."""
        c = self.criteria
        ok = True
        if "stood_at_end" in c:
            ok &= bool(m["stood"]) and m["time_to_stand_s"] is not None
        if c.get("must_stand"):  # stood up (eqs. 8 and 9) at some time: a dog that crawls there does not count
            ok &= m["time_to_stand_s"] is not None
        if "min_stood_fraction" in c:
            ok &= m["stood_fraction"] is not None and m["stood_fraction"] >= c["min_stood_fraction"]
        if "max_final_distance" in c:
            ok &= m["final_distance"] <= c["max_final_distance"]
        if "max_mean_distance" in c:
            ok &= m["mean_distance"] <= c["max_mean_distance"]
        if "min_distance" in c:
            ok &= m["distance"] >= c["min_distance"]
        if "min_forward" in c:
            ok &= m["forward"] >= c["min_forward"]
        if "min_heading_change" in c:  # signed: positive means at least this far to the left
            want = c["min_heading_change"]
            ok &= m["heading_change_deg"] >= want if want > 0 else m["heading_change_deg"] <= want
        if "max_abs_heading_change" in c:  # keeps going the way it faced
            ok &= abs(m["heading_change_deg"]) <= c["max_abs_heading_change"]
        if "min_afloat" in c:
            ok &= m["afloat"] >= c["min_afloat"]
        if c.get("no_fall"):
            ok &= not m["fell"]
        return bool(ok)


F1_TILT_WEIGHT = 100.0  # F1 shaping for the stand tasks: eq. 10's tilt terms against its height in mm (fitness.py)
HEAD_PENALTY = 100.0  # F3 shaping for the water tasks: per step with the head under water (fitness.py)
JITTER = 2.0  # degrees: every start's joint angles are perturbed (Condition), training and evaluation seeds differ


def _lights(points, yaw=0.0, seed=0):
    return tuple(Condition("stand", yaw, tuple(light.fixed(x, y)), JITTER, seed + k) for k, (x, y) in enumerate(points))


def _placed(starts, seed, posture, jitter=JITTER):
    """Conditions from (yaw, light x, light y) triples: for tasks whose fitness ignores the light, the
    light still varies, so that the behaviour is evolved not to depend on where it is (a composition
    runs stand-up with the light wherever the dog is to walk next)."""
    return tuple(Condition(posture, yaw, tuple(light.fixed(x, y)), jitter, seed + k)
                 for k, (yaw, x, y) in enumerate(starts))


# What drawn starts are, per task (evolution.starts; docs/robustness.md gives the ranges): the
# headings are uniform over the circle and the physics varies on every task
FAR, PLACED = Lights("far"), Lights("placed", (1.0, 3.0), (-180.0, 180.0))
LAND_STARTS = StartDistribution(("stand",), JITTER, FAR, Physics())
WATER_STARTS = StartDistribution(("stand",), JITTER, FAR, WATER_PHYSICS, water=True)


def _headings(yaws, seed, posture="stand", jitter=JITTER):
    return tuple(Condition(posture, yaw, jitter_deg=jitter, seed=seed + k) for k, yaw in enumerate(yaws))


TASKS = {t.name: t for t in [
    Task("stand-up", "from lying on its right side to standing on four legs, and keeping balance (F1)",
         "land", "F1", 4.0,
         # lying starts, two half-way up (a curriculum) and two standing: the report's behaviour 3
         # (keeping balance on four legs after getting up) is selected for directly
         train=_placed(((0, 10.0, 0.0), (90, 2.0, 0.0), (180, 0.0, 2.0), (270, -1.5, -1.5)), 0, "lie-right", 3.0)
         + _placed(((30, 2.0, 1.0), (210, -1.0, 1.5)), 40, "lean-right", 3.0)
         + _placed(((60, 1.5, -1.0), (240, 10.0, 0.0)), 50, "stand", 3.0),
         evaluate=_placed(((45, 1.2, 1.6), (135, -2.0, 0.5), (225, 0.5, -2.5), (315, 10.0, 0.0)), 100, "lie-right",
                          3.0),
         criteria={"stood_at_end": True}, f1_tilt_weight=F1_TILT_WEIGHT,
         starts=StartDistribution(("lie-right",), 3.0, PLACED, Physics())),
    Task("stand", "standing on four legs and keeping balance when pushed (the report's behaviour 3; F1)",
         "land", "F1", 8.0,
         train=_placed(((0, 2.0, 0.0), (120, 0.0, 2.0), (240, -1.5, -1.5)), 60, "stand"),
         evaluate=_placed(((60, 1.2, 1.6), (180, -2.0, 0.5), (300, 0.5, -2.5)), 160, "stand"),
         criteria={"stood_at_end": True, "must_stand": True, "min_stood_fraction": 0.9, "no_fall": True},
         f1_tilt_weight=F1_TILT_WEIGHT, starts=StartDistribution(("stand",), JITTER, PLACED, Physics(push=60.0))),
    # the land sequence's middle: stand-up leaves the dog crouched, twisted and leaning at eq. 9's
    # margin (dog/postures.py); balance straightens it and keeps it standing
    Task("balance", "from the stand-up's crouch to standing straight, and keeping balance (F1)", "land", "F1", 8.0,
         train=_placed(((0, 2.0, 0.0), (120, 0.0, 2.0), (240, -1.5, -1.5)), 70, "crouch"),
         evaluate=_placed(((60, 1.2, 1.6), (180, -2.0, 0.5), (300, 0.5, -2.5)), 170, "crouch"),
         criteria={"stood_at_end": True, "must_stand": True, "min_stood_fraction": 0.9, "no_fall": True},
         f1_tilt_weight=F1_TILT_WEIGHT, starts=StartDistribution(("crouch",), 3.0, PLACED, Physics())),
    Task("walk", "four-legged walking forward (F2 with a far light ahead)", "land", "F2", 8.0,
         train=_headings((0, 120, 240), 0),
         evaluate=_headings((60, 180, 300), 100),
         criteria={"min_forward": 1.0, "max_abs_heading_change": 45.0, "no_fall": True}, starts=LAND_STARTS),
    Task("walk-to-light", "walk to a light placed ahead, to the side or behind (F2)", "land", "F2", 12.0,
         train=_lights([(1.5, 0.0), (1.0, 1.0), (1.0, -1.0), (-1.5, 0.0)]),
         evaluate=_lights([(1.4, 0.5), (0.0, 1.5), (0.0, -1.5), (-1.4, -0.5)], seed=100),
         criteria={"max_final_distance": 0.4, "no_fall": True}, starts=replace(LAND_STARTS, lights=PLACED)),
    Task("follow-light", "follow a light that moves (F2)", "land", "F2", 15.0,
         train=(Condition("stand", 0.0, tuple(light.line(1.0, 0.0, 0.1, 0.05))),
                Condition("stand", 0.0, tuple(light.circle(0.0, 0.0, 1.2, 0.15)))),
         evaluate=(Condition("stand", 0.0, tuple(light.line(1.0, 0.0, 0.1, -0.05))),
                   Condition("stand", 0.0, tuple(light.waypoints([(1, 0), (1.5, 1), (0.5, 1.5)], 0.12)))),
         criteria={"max_mean_distance": 0.8, "no_fall": True},
         starts=replace(LAND_STARTS, lights=Lights("moving", (0.5, 1.5), (-60.0, 60.0), (0.05, 0.12)))),
    Task("swim", "swim straight, staying afloat (F3 with a far light ahead)", "water", "F3", 10.0,
         train=_headings((0, 90), 0),
         evaluate=_headings((45, 200), 100),
         criteria={"min_forward": 0.5, "min_afloat": 0.9}, gait="trot", f3_head_penalty=HEAD_PENALTY,
         starts=WATER_STARTS),
    Task("swim-left", "turn left while swimming (F3 with the light on the left)", "water", "F3", 10.0,
         train=_lights([(0.0, 3.0)]) + _lights([(0.0, 3.0)], 90.0, 1),
         evaluate=_lights([(0.5, 3.0)], 45.0, 100) + _lights([(0.0, 3.0)], 200.0, 101),
         criteria={"min_heading_change": 45.0, "min_afloat": 0.9}, gait="trot", f3_head_penalty=HEAD_PENALTY,
         starts=replace(WATER_STARTS, lights=Lights("placed", (2.5, 3.5), (60.0, 120.0)))),
    Task("swim-right", "turn right while swimming (F3 with the light on the right)", "water", "F3", 10.0,
         train=_lights([(0.0, -3.0)]) + _lights([(0.0, -3.0)], 90.0, 1),
         evaluate=_lights([(0.5, -3.0)], 45.0, 100) + _lights([(0.0, -3.0)], 200.0, 101),
         criteria={"min_heading_change": -45.0, "min_afloat": 0.9}, gait="trot", f3_head_penalty=HEAD_PENALTY,
         starts=replace(WATER_STARTS, lights=Lights("placed", (2.5, 3.5), (-120.0, -60.0)))),
    # 40 s: the dog swims at 0.12-0.22 m/s and turns at about 4.5 deg/s, so a light 3 m behind it is
    # 30-60 s away (the water composition gives the same sequence 40 s)
    Task("swim-to-light", "swim to a light (F3, alpha 30, beta 15, gamma 15)", "water", "F3", 40.0,
         train=_lights([(1.5, 0.0), (1.0, 1.0), (1.0, -1.0), (0.0, 1.5), (0.0, -1.5)]),
         evaluate=_lights([(1.4, 0.5), (0.4, 1.4), (0.4, -1.4)], seed=100),
         criteria={"max_final_distance": 0.5, "min_afloat": 0.9}, gait="trot", f3_head_penalty=HEAD_PENALTY,
         starts=replace(WATER_STARTS, lights=PLACED)),
    Task("swim-follow-light", "follow a moving light while swimming (F3)", "water", "F3", 20.0,
         train=(Condition("stand", 0.0, tuple(light.line(1.0, 0.0, 0.08, 0.04))),
                Condition("stand", 0.0, tuple(light.line(1.0, 0.0, 0.08, -0.04)), JITTER, 1)),
         evaluate=(Condition("stand", 30.0, tuple(light.line(1.0, 0.3, 0.085, -0.02)), JITTER, 100),
                   Condition("stand", 200.0, tuple(light.line(1.2, -0.2, 0.07, 0.05)), JITTER, 101)),
         criteria={"max_mean_distance": 0.9, "min_afloat": 0.9}, gait="trot", f3_head_penalty=HEAD_PENALTY,
         starts=replace(WATER_STARTS, lights=Lights("moving", (0.8, 1.5), (-45.0, 45.0), (0.04, 0.09)))),
]}


def get_task(name: str) -> Task:
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}; the tasks are: {', '.join(TASKS)}")
    return TASKS[name]


def with_servo_strength(task: Task, factor: float) -> Task:
    """``task`` for a dog whose servos (gains and torque limits) are ``factor`` times its own: every
    drawn and named start's motor factor times it (EvolveConfig.motor_strength; 1 gives ``task``)."""
    if factor == 1.0:
        return task

    def scale(conds):
        return tuple(replace(c, motor_strength=c.motor_strength * factor) for c in conds)

    return replace(task, train=scale(task.train), evaluate=scale(task.evaluate),
                   starts=replace(task.starts, servo_strength=task.starts.servo_strength * factor))


def with_cpg_feedback(task: Task, feedback: float) -> Task:
    """``task`` with the CPG's load feedback at ``feedback`` (0 to 1; EvolveConfig.cpg_feedback)."""
    return task if feedback == task.cpg_feedback else replace(task, cpg_feedback=float(feedback))


def world_light(row, yaw_deg: float) -> np.ndarray:
    """A light row given in the dog's start frame, rotated into the world by the start heading."""
    r = np.array(row, float)
    c, s = np.cos(np.deg2rad(yaw_deg)), np.sin(np.deg2rad(yaw_deg))

    def rot(x, y):
        return c * x - s * y, s * x + c * y

    kind = int(r[0])
    r[1], r[2] = rot(r[1], r[2]) if kind != light.WAYPOINTS else (r[1], r[2])
    if kind == light.LINE:
        r[4], r[5] = rot(r[4], r[5])
    elif kind == light.CIRCLE:
        r[6] += np.deg2rad(yaw_deg)
    elif kind == light.WAYPOINTS:
        for k in range(4):
            r[3 + 2 * k], r[4 + 2 * k] = rot(r[3 + 2 * k], r[4 + 2 * k])
    return r
