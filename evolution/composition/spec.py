"""Behaviour composition (docs/report.md §6): evolved controllers run in sequence or by arbitration on
sensed conditions, batched on the device (``evolution.composition.kernels``).

A composition is described in TOML::

    name = "land"
    env = "land"                 # or "water"
    posture = "lie-right"        # start posture of every evaluation condition
    duration_s = 30.0
    default = "walk-to-light"    # the behaviour when no rule matches
    dwell_s = 0.5                # a behaviour runs at least this long before another takes over
    blend_s = 0.3                # servo targets blend from the old controller to the new one
    criteria = { max_final_distance = 0.5, stood_at_end = true }   # evolution.tasks.CRITERIA
    stood_bonus = 0.0            # land: per step stood (eqs. 8, 9), off F2 or onto F1; 0 = the report's fitness
    fitness = "F2"               # land: "F2" (the default, to a light) or "F1" (standing); water is F3
    calm_spin = 0.0              # F1: the stood bonus counts only while the torso turns slower (rad/s; 0 = off)
    bonus_tilt = 0.0             # F1: ... and only while the tilt sum and torso height exceed these stricter
    bonus_height = 0.0           #     thresholds than eqs. 8-9's 1.8 and 0.14 m (0 = the equations' own)
    bonus_posture = 0.0          # F1: ... times 1 - this x the network's targets' distance from the neutral posture
    success_bonus = 0.0          # tuning: taken off a start's fitness where it meets the criteria (0 = off)

    [behaviours]                 # name -> a shipped behaviour, a run directory or a best.npz
    stand-up = "stand-up"
    walk-to-light = "walk-to-light"

    [[rule]]                     # rules in priority order: the first whose clauses all hold wins
    use = "stand-up"
    when = ["upright < 1.8"]     # clauses: QUANTITY < VALUE or QUANTITY > VALUE
    enter = ["upright < 1.3"]    # optional: must also hold to take over (from another behaviour or at the start)

    [[condition]]                # evaluation conditions (lights in the start frame, m)
    yaw_deg = 30.0
    light = [2.0, 0.5]
    light_velocity = [0.0, 0.05] # optional: the light moves on a line (m/s, start frame)

A behaviour may be one tuned inside the composition (``dogevo tune``, evolution.tune); its recipe
is then kept with the composition, so that ``dogevo reproduce`` makes it again from ``from``::

    [tuned.walk-to-light]        # [behaviours] walk-to-light names the tuned file
    from = "walk-to-light"       # the behaviour the tuning started from
    population = 32
    generations = 40
    seed = 1
    sigma0 = 0.1

Quantities: ``upright`` (cos roll + cos pitch, 2 = level), ``height`` (torso, m), ``bearing`` (deg
to the light, positive left), ``abs_bearing``, ``distance`` (m, to the light, capped at 5), ``water``
(1 while the torso is wet), ``time`` (s), ``spin`` (the torso's angular speed, rad/s: a dog
rolling through upright is not standing still). Relative paths in ``[behaviours]`` are relative to the file.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, replace

import tomllib

from dog import light as L

from ..starts import WATER_PHYSICS, Lights, Physics, StartDistribution
from ..tasks import CRITERIA, F1_TILT_WEIGHT, HEAD_PENALTY, PLACED, Condition, Task
from .kernels import MAX_BEHAVIOURS, MAX_CLAUSES

QUANTITIES = {"upright": 0, "height": 1, "bearing": 2, "abs_bearing": 3, "distance": 4, "water": 5, "time": 6,
              "spin": 7}
SHIPPED = os.path.join(os.path.dirname(os.path.dirname(__file__)), "compositions")
_CLAUSE = re.compile(r"^\s*([a-z_]+)\s*([<>])\s*(-?\d+(?:\.\d*)?(?:[eE]-?\d+)?)\s*$")
_KEYS = {"name", "env", "posture", "duration_s", "default", "dwell_s", "blend_s", "criteria", "behaviours", "rule",
         "condition", "summary", "train", "arbiter", "tuned", "stood_bonus", "starts",
         "fitness", "calm_spin", "bonus_tilt", "bonus_height", "bonus_posture", "success_bonus"}
_STARTS_KEYS = {"light": str, "light_distance": list, "light_bearing": list, "light_speed": list, "jitter_deg": float}
_CONDITION_KEYS = {"yaw_deg", "light", "light_velocity", "jitter_deg", "seed"}
_TUNE_KEYS = {"from": str, "optimizer": str, "population": int, "generations": int, "seed": int, "sigma0": float,
              "stood_bonus": float, "success_bonus": float, "then": list, "train_starts": int,
              "validation_starts": int, "candidates": int}
_STAGE_KEYS = {"generations": int, "seed": int, "sigma0": float, "stood_bonus": float, "success_bonus": float,
               "optimizer": str, "train_starts": int, "validation_starts": int}


@dataclass(frozen=True)
class Rule:
    use: str
    clauses: tuple  # ((quantity, "<" or ">", value), ...)
    enter: tuple = ()  # clauses that must also hold to take over from another behaviour


@dataclass(frozen=True)
class TuneStage:
    """One tuning run; a later stage starts from the previous stage's best."""

    generations: int = 20
    seed: int = 0
    sigma0: float = 0.1
    stood_bonus: float | None = None  # the composition's F2 shaping for this stage (None: the file's)
    success_bonus: float | None = None  # ... and its success bonus (None: the file's)
    # this stage's optimiser and starts (None: the recipe's): a recipe can end on drawn starts
    optimizer: str | None = None
    train_starts: int | None = None
    validation_starts: int | None = None


@dataclass(frozen=True)
class TuneRecipe:
    """How a behaviour of a composition was tuned inside it (evolution.tune.tune_recipe): a first
    run from ``start``, then the ``then`` stages, each from the one before's best."""

    behaviour: str
    start: str  # the behaviour the tuning started from (a shipped name, run directory or .npz; relative to the file)
    optimizer: str = "rcga"  # or "cma": separable CMA-ES, as the recipes (evolution.recipes)
    population: int = 32
    generations: int = 20
    seed: int = 0
    sigma0: float = 0.1
    stood_bonus: float | None = None
    success_bonus: float | None = None
    then: tuple = ()  # TuneStage, ...
    train_starts: int = 0  # > 0: that many starts drawn afresh per generation instead of the [[train]] ones
    validation_starts: int = 0  # > 0: best.npz chosen on that many validation starts (of the last candidates)
    candidates: int = 8

    def stages(self) -> tuple:
        return (TuneStage(self.generations, self.seed, self.sigma0, self.stood_bonus, self.success_bonus),) \
            + tuple(self.then)

    def stage_options(self, st: TuneStage) -> dict:
        """Stage ``st``'s optimizer, train_starts and validation_starts: its own, else this recipe's."""
        return {k: getattr(self, k) if getattr(st, k) is None else getattr(st, k)
                for k in ("optimizer", "train_starts", "validation_starts")}

    def first_stages(self, n: int) -> TuneRecipe:
        """This recipe cut to its first ``n`` stages (a CompositionError unless it has that many)."""
        if not 1 <= n <= len(self.stages()):
            raise CompositionError(f"[tuned.{self.behaviour}] has {len(self.stages())} stage(s): --stages must be "
                                   f"1 to {len(self.stages())}, not {n}")
        return replace(self, then=tuple(self.then)[: n - 1])


@dataclass(frozen=True)
class Composition:
    name: str
    env: str
    posture: str
    duration_s: float
    default: str
    behaviours: tuple  # ((name, source), ...)
    rules: tuple
    conditions: tuple  # tasks.Condition
    criteria: dict
    dwell_s: float = 0.5
    blend_s: float = 0.3
    summary: str = ""
    train: tuple = ()  # conditions an evolved arbiter is trained on (disjoint from ``conditions``)
    arbiter: str = ""  # an evolved arbiter (evolution.arbiter, a best.npz or run directory) instead of the rules
    tuned: tuple = ()  # TuneRecipe per behaviour that was tuned inside this composition
    stood_bonus: float = 0.0  # shaping for tuning and arbiters, per step stood: off F2, onto F1 (0: the report's)
    starts: Lights = PLACED  # where drawn starts put the light ([starts] in the file; evolution.starts)
    jitter_deg: float = 3.0  # drawn starts' joint jitter
    fitness: str = "F2"  # on land, "F2" or "F1" (a sequence that ends standing); water is always F3
    calm_spin: float = 0.0  # F1: the stood bonus counts only while the torso turns slower (rad/s; 0 = off)
    bonus_tilt: float = 0.0  # F1: the stood bonus asks for a tilt sum above this (0: eq. 9's 1.8)
    bonus_height: float = 0.0  # F1: ... and a torso above this (m; 0: eq. 8's 0.14)
    bonus_posture: float = 0.0  # F1: the bonus times 1 - this x the targets' distance from neutral (0: off)
    success_bonus: float = 0.0  # tuning: per start that meets the criteria, off its fitness (0: off)

    def task(self, gait: str = "walk") -> Task:
        """The task this composition is evaluated as (on land F2, or F1 with the stand tasks' tilt
        weight; in water F3 with the water tasks' head-under-water penalty, as its behaviours were
        evolved), its CPG in ``gait``."""
        water = self.env == "water"
        dist = StartDistribution((self.posture,), self.jitter_deg, self.starts, WATER_PHYSICS if water else Physics(),
                                 water=water)
        fitness = "F3" if water else self.fitness
        return Task(self.name, self.summary, self.env, fitness, self.duration_s,
                    train=self.conditions, evaluate=self.conditions, criteria=dict(self.criteria), gait=gait,
                    f1_tilt_weight=F1_TILT_WEIGHT if fitness == "F1" else 1.0,
                    f3_head_penalty=HEAD_PENALTY if water else 0.0, starts=dist)


class CompositionError(ValueError):
    pass


def _near(base: str, src: str) -> str:
    """``src`` relative to the composition file's folder if such a file exists there, else as given
    (a shipped name, or a path relative to the working directory)."""
    local = os.path.join(base, src)
    return local if os.path.exists(local) else src


def shipped_compositions() -> list:
    return sorted(f[:-5] for f in os.listdir(SHIPPED) if f.endswith(".toml")) if os.path.isdir(SHIPPED) else []


def composition_manifest() -> dict:
    """SHIPPED/manifest.json: per shipped composition with outcomes on record, how it was tuned and
    its success per evaluation condition on the machine it was tuned on ({} if there is none)."""
    import json

    path = os.path.join(SHIPPED, "manifest.json")
    if not os.path.exists(path):
        return {}
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def load_composition(what: str) -> Composition:
    """A composition from a TOML file or a shipped name (``land``, ``water``)."""
    path = what if what.endswith(".toml") else os.path.join(SHIPPED, f"{what}.toml")
    try:
        with open(path, "rb") as f:
            d = tomllib.load(f)
    except FileNotFoundError:
        raise CompositionError(f"{what}: no such composition file (shipped: {', '.join(shipped_compositions())})") \
            from None
    except tomllib.TOMLDecodeError as e:
        raise CompositionError(f"{path}: malformed TOML ({e})") from None

    def need(k, kind):
        if k not in d:
            raise CompositionError(f"{path}: missing key {k!r}")
        if not isinstance(d[k], kind):
            raise CompositionError(f"{path}: {k!r} must be a {kind.__name__}")
        return d[k]

    unknown = set(d) - _KEYS
    if unknown:
        raise CompositionError(f"{path}: unknown key(s) {', '.join(sorted(unknown))}; "
                               f"known: {', '.join(sorted(_KEYS))}")
    env = need("env", str)
    if env not in ("land", "water"):
        raise CompositionError(f"{path}: env must be 'land' or 'water', not {env!r}")
    base = os.path.dirname(os.path.abspath(path))
    behaviours = []
    for name, src in need("behaviours", dict).items():
        behaviours.append((name, _near(base, src)))
    names = [b[0] for b in behaviours]
    rules = []
    for k, r in enumerate(d.get("rule", [])):
        if r.get("use") not in names:
            raise CompositionError(f"{path}: rule {k + 1} uses {r.get('use')!r}, not one of the behaviours {names}")
        unknown_r = set(r) - {"use", "when", "enter"}
        if unknown_r:
            raise CompositionError(f"{path}: rule {k + 1}: unknown key(s) {', '.join(sorted(unknown_r))} "
                                   f"(known: use, when, enter)")
        lists = []
        for key in ("when", "enter"):
            when = r.get(key, [])
            if not isinstance(when, list) or len(when) > MAX_CLAUSES:
                raise CompositionError(f"{path}: rule {k + 1}: {key!r} must be a list of at most {MAX_CLAUSES} "
                                       f"clauses")
            clauses = []
            for c in when:
                m = _CLAUSE.match(str(c))
                if not m or m.group(1) not in QUANTITIES:
                    raise CompositionError(f"{path}: rule {k + 1}: cannot read clause {c!r} (QUANTITY < VALUE or "
                                           f"QUANTITY > VALUE; quantities: {', '.join(QUANTITIES)})")
                clauses.append((m.group(1), m.group(2), float(m.group(3))))
            lists.append(tuple(clauses))
        rules.append(Rule(r["use"], *lists))
    default = need("default", str)
    if default not in names:
        raise CompositionError(f"{path}: default {default!r} is not one of the behaviours {names}")
    posture = d.get("posture", "stand")

    def conditions(key):
        conds = []
        for k, c in enumerate(d.get(key, [])):
            unknown_c = set(c) - _CONDITION_KEYS
            if unknown_c:
                raise CompositionError(f"{path}: {key} {k + 1}: unknown key(s) {', '.join(sorted(unknown_c))} "
                                       f"(known: {', '.join(sorted(_CONDITION_KEYS))})")
            lt, vel = c.get("light", [10.0, 0.0]), c.get("light_velocity", [0.0, 0.0])
            for what, v in (("light", lt), ("light_velocity", vel)):
                if not (isinstance(v, list) and len(v) == 2 and all(isinstance(x, (int, float)) for x in v)):
                    raise CompositionError(f"{path}: {key} {k + 1}: {what} must be [x, y] (m, m/s)")
            row = L.line(*map(float, lt), *map(float, vel)) if "light_velocity" in c else L.fixed(*map(float, lt))
            conds.append(Condition(posture, float(c.get("yaw_deg", 0.0)), tuple(row),
                                   float(c.get("jitter_deg", 0.0)), int(c.get("seed", 0))))
        return tuple(conds)

    criteria = d.get("criteria", {})
    if not isinstance(criteria, dict) or set(criteria) - set(CRITERIA):
        bad = sorted(set(criteria) - set(CRITERIA)) if isinstance(criteria, dict) else criteria
        raise CompositionError(f"{path}: criteria {bad}: known criteria {', '.join(CRITERIA)}")
    stood_bonus = d.get("stood_bonus", 0.0)
    if not isinstance(stood_bonus, (int, float)) or isinstance(stood_bonus, bool) or stood_bonus < 0:
        raise CompositionError(f"{path}: stood_bonus must be a number >= 0, not {stood_bonus!r}")
    if stood_bonus and env != "land":
        raise CompositionError(f"{path}: stood_bonus shapes the land fitness (F1 or F2); env is {env!r}")
    fitness = d.get("fitness", "F2")
    if env == "water" and "fitness" in d or fitness not in ("F1", "F2"):
        raise CompositionError(f"{path}: fitness = {fitness!r}: on land \"F1\" or \"F2\" (water is always F3)")
    calm_spin = d.get("calm_spin", 0.0)
    if not isinstance(calm_spin, (int, float)) or isinstance(calm_spin, bool) or calm_spin < 0 \
            or calm_spin and fitness != "F1":
        raise CompositionError(f"{path}: calm_spin = {calm_spin!r}: a number >= 0 (rad/s), with fitness = \"F1\"")
    margins = {k: d.get(k, 0.0) for k in ("bonus_tilt", "bonus_height", "bonus_posture")}
    for (k, v), (top, what) in zip(margins.items(), ((2.0, "threshold, 0-2 (0: eq. 9's own)"),
                                                     (0.5, "threshold, 0-0.5 m (0: eq. 8's own)"),
                                                     (1.0, "posture weight, 0-1 (0: off)"))):
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not 0 <= v <= top or v and fitness != "F1":
            raise CompositionError(f"{path}: {k} = {v!r}: the F1 bonus's {what}, with fitness = \"F1\"")
    success_bonus = d.get("success_bonus", 0.0)
    if not isinstance(success_bonus, (int, float)) or isinstance(success_bonus, bool) or success_bonus < 0:
        raise CompositionError(f"{path}: success_bonus must be a number >= 0, not {success_bonus!r}")
    conds, train = conditions("condition"), conditions("train")
    if not conds:
        raise CompositionError(f"{path}: no [[condition]]")
    if set(conds) & set(train):
        raise CompositionError(f"{path}: a [[train]] condition is also an evaluation [[condition]]")
    if len(behaviours) > MAX_BEHAVIOURS:
        raise CompositionError(f"{path}: at most {MAX_BEHAVIOURS} behaviours")
    arbiter = d.get("arbiter", "")
    if arbiter:
        arbiter = _near(base, arbiter)
    if not isinstance(d.get("tuned", {}), dict):
        raise CompositionError(f"{path}: 'tuned' must be a table of [tuned.BEHAVIOUR] recipes")
    def checked(table, keys, where):  # a recipe's or a stage's keys, typed
        for k, v in table.items():
            kind = keys.get(k)
            if kind is None or not isinstance(v, (int, float) if kind is float else kind) or isinstance(v, bool):
                raise CompositionError(f"{path}: {where} {k} = {v!r}: known keys {', '.join(keys)} (from a "
                                       f"string, sigma0 and the two bonuses numbers, then a list of stages, "
                                       f"the others integers)")
        return {k: float(v) if keys[k] is float else v for k, v in table.items()}

    tuned = []
    for name, r in d.get("tuned", {}).items():
        if name not in names:
            raise CompositionError(f"{path}: [tuned.{name}] is not one of the behaviours {names}")
        if not isinstance(r, dict) or "from" not in r:
            raise CompositionError(f"{path}: [tuned.{name}] needs from = \"BEHAVIOUR\" (where the tuning started)")
        opts = checked(r, _TUNE_KEYS, f"[tuned.{name}]")
        then = []
        for k, st in enumerate(opts.pop("then", [])):
            if not isinstance(st, dict):
                raise CompositionError(f"{path}: [tuned.{name}] then[{k}] must be a table of stage keys")
            then.append(TuneStage(**checked(st, _STAGE_KEYS, f"[tuned.{name}] then[{k}]")))
        opts.pop("from")
        for where, o in [(f"[tuned.{name}]", opts.get("optimizer"))] + [
                (f"[tuned.{name}] then[{k}]", st.optimizer) for k, st in enumerate(then)]:
            if o is not None and o not in ("rcga", "cma"):
                raise CompositionError(f"{path}: {where} optimizer = {o!r}: \"rcga\" or \"cma\"")
        for where, table in [(f"[tuned.{name}]", opts)] + [(f"[tuned.{name}] then[{k}]", vars(st))
                                                          for k, st in enumerate(then)]:
            for b in ("stood_bonus", "success_bonus"):
                if (table.get(b) or 0.0) < 0:
                    raise CompositionError(f"{path}: {where} {b} = {table[b]!r}: a number >= 0")
        tuned.append(TuneRecipe(name, _near(base, r["from"]), then=tuple(then), **opts))
    lights, jitter = _starts_table(path, d.get("starts", {}))
    return Composition(str(d.get("name", os.path.basename(path)[:-5])), env, posture, float(need("duration_s", float)),
                       default, tuple(behaviours), tuple(rules), conds, dict(criteria),
                       float(d.get("dwell_s", 0.5)), float(d.get("blend_s", 0.3)), str(d.get("summary", "")),
                       train, str(arbiter), tuple(tuned), float(stood_bonus), lights, jitter, fitness,
                       float(calm_spin), float(margins["bonus_tilt"]), float(margins["bonus_height"]),
                       float(margins["bonus_posture"]), float(success_bonus))


def _starts_table(path, t) -> tuple:
    """The [starts] table: (starts.Lights, jitter_deg). Keys: light = "far" | "placed" | "moving",
    light_distance = [lo, hi] (m), light_bearing = [lo, hi] (deg, positive left), light_speed =
    [lo, hi] (m/s, moving lights), jitter_deg."""
    if not isinstance(t, dict):
        raise CompositionError(f"{path}: [starts] must be a table")
    for k, v in t.items():
        kind = _STARTS_KEYS.get(k)
        if kind is None:
            raise CompositionError(f"{path}: [starts] {k}: known keys {', '.join(_STARTS_KEYS)}")
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) if kind is float else isinstance(v, kind)
        if kind is list:
            ok = ok and len(v) == 2 and all(isinstance(x, (int, float)) for x in v) and v[0] <= v[1]
        if not ok:
            raise CompositionError(f"{path}: [starts] {k} = {v!r}: expected "
                                   + {str: "far, placed or moving", list: "[low, high]", float: "a number"}[kind])
    kind = t.get("light", PLACED.kind)
    if kind not in ("far", "placed", "moving"):
        raise CompositionError(f"{path}: [starts] light = {kind!r}: far, placed or moving")
    lights = Lights(kind, tuple(map(float, t.get("light_distance", PLACED.distance))),
                    tuple(map(float, t.get("light_bearing", PLACED.bearing))),
                    tuple(map(float, t.get("light_speed", PLACED.speed))))
    return lights, float(t.get("jitter_deg", 3.0))
