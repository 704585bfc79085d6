"""Start distributions: every task draws its starts from a documented distribution, and success is
a proportion of starts drawn from it (with its Wilson interval), not an outcome on a few fixed starts.

A start (``tasks.Condition``) is drawn as: the posture, a heading uniform over the full circle, every
joint angle of the posture perturbed by N(0, ``jitter_deg``), the light (far ahead, placed at a
distance and bearing drawn from ranges, or moving on a line, circle or waypoint path of random
direction and speed), and physical variation (``Physics``): ground friction, body mass, servo
strength, water density and a short horizontal push on the torso at a random time. ``Physics.scaled``
widens every range about its nominal value or, with 0, switches it off.

Seed streams are disjoint by construction: a draw is keyed by (stream, seed[, generation]) through
``numpy.random.SeedSequence``; training uses "train" (a fresh draw every generation, the same for
every individual of it), stopping and selection "validation", reported numbers "test".

    starts = draw(get_task("walk-to-light"), 64, seed=0, stream="test")
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

from dog import light as L


@dataclass(frozen=True)
class Condition:
    """One start: the posture, the heading (degrees about z), the light (a dog.light row in the
    dog's start frame) and a perturbation: every leg, torso and neck joint angle of the posture plus
    a normal deviate of ``jitter_deg`` (standard deviation, degrees) drawn from ``seed``, so that
    conditions differ by more than round-off (on flat ground the heading alone changes nothing)."""

    posture: str = "stand"
    yaw_deg: float = 0.0
    light: tuple = tuple(L.fixed(10.0, 0.0))
    jitter_deg: float = 0.0
    seed: int = 0
    # physical variation (evolution.starts): factors on the model's ground friction, body masses and
    # servo strength; water density (kg/m^3, 0: the Water's own); a push (start s, duration s, fx N,
    # fy N: a horizontal force on the torso, world frame; () for none)
    friction: float = 1.0
    mass_scale: float = 1.0
    motor_strength: float = 1.0
    water_density: float = 0.0
    push: tuple = ()
    sensor_noise: float = 0.0  # standard deviation of the noise on every network input, each control period
    # a rounding-sized change of every joint angle (+-nudge_rad, signs from nudge_seed; starts.nudged)
    nudge_rad: float = 0.0
    nudge_seed: int = 0

    def physical(self) -> bool:
        """Whether this start changes the physics (not only the pose and the light)."""
        return (self.friction, self.mass_scale, self.motor_strength, self.water_density) != (1.0, 1.0, 1.0, 0.0) \
            or bool(self.push) or self.sensor_noise > 0


STREAMS = {"train": 0, "validation": 1, "test": 2}
VARIATIONS = ("friction", "mass", "motor", "density", "push", "noise")


@dataclass(frozen=True)
class Physics:
    """Ranges of the physical variation (uniform draws; factors are on the model's own values).

    friction: ground and contact friction factor; mass: every body's mass and inertia factor;
    motor: servo gain and torque limit factor; density: water density, kg/m^3 (water only);
    push: the largest horizontal force on the torso, N, held for ``push_s`` at a time uniform in
    the middle half of the episode, in a uniform direction (0: no push); noise: the largest
    standard deviation of the Gaussian noise added to every network input at every control period
    (inputs are of order 1; each start draws its own deviation up to it)."""

    friction: tuple = (0.7, 1.3)
    mass: tuple = (0.9, 1.1)
    motor: tuple = (0.9, 1.1)
    density: tuple = (997.0, 1025.0)  # fresh water to sea water
    push: float = 10.0
    push_s: float = 0.1
    noise: float = 0.02

    NOMINAL = {"friction": 1.0, "mass": 1.0, "motor": 1.0}  # factors; density widens about its range's middle

    def scaled(self, **width) -> Physics:
        """Each named range's half-width about its nominal value times the given factor (0 switches
        that variation off; 2 doubles it); ``all=X`` for every one."""
        every = width.pop("all", None)
        unknown = set(width) - set(VARIATIONS)
        if unknown:
            raise ValueError(f"unknown variation(s) {', '.join(sorted(unknown))}; variations: {', '.join(VARIATIONS)}")
        out = self
        for name in VARIATIONS:
            k = width.get(name, every)
            if k is None:
                continue
            if not np.isfinite(k) or k < 0:
                raise ValueError(f"variation {name}: the width factor must be >= 0, not {k}")
            if name in ("push", "noise"):
                out = replace(out, **{name: getattr(self, name) * k})
            else:
                lo, hi = getattr(self, name)
                c = self.NOMINAL.get(name, 0.5 * (lo + hi))
                out = replace(out, **{name: (c + k * (lo - c), c + k * (hi - c))})
        return out


NO_PHYSICS = Physics().scaled(all=0.0)
# In water the mass factor is the dog's density too (its volume is fixed): the report's dog (970
# kg/m^3) is lighter than the water, and its heavier variants are kept so (x1.02: 989 kg/m^3, below
# fresh water's 997). With x0.9-1.1 two starts in five drew a dog denser than the water, and every
# one of those sank (the swimmers kept their head up 3-90% of the time, against 90-100% on every
# start with the dog 1% lighter than the water or more): a different task, not a variation of it.
WATER_PHYSICS = Physics(mass=(0.9, 1.02), push=5.0)


@dataclass(frozen=True)
class Lights:
    """How the light is placed, in the dog's start frame: ``far`` (10 m straight ahead: tasks whose
    fitness wants a direction), ``placed`` (fixed, at a distance and bearing drawn from the ranges,
    degrees, positive to the left) or ``moving`` (starting so placed, then on a line of random
    direction, a circle about the dog or through random waypoints, at a speed drawn from ``speed``,
    m/s)."""

    kind: str = "far"
    distance: tuple = (1.0, 3.0)
    bearing: tuple = (-180.0, 180.0)
    speed: tuple = (0.05, 0.12)
    paths: tuple = ("line", "circle", "waypoints")


@dataclass(frozen=True)
class StartDistribution:
    postures: tuple = ("stand",)
    jitter_deg: float = 2.0
    lights: Lights = field(default_factory=Lights)
    physics: Physics = field(default_factory=Physics)
    water: bool = False  # density varies only in water; friction only on land
    # the body's servo strength (every servo's gain and torque limit) as a factor on the dog's own: an
    # actuator study's body (EvolveConfig.motor_strength); each start's drawn motor factor is times it
    servo_strength: float = 1.0

    def describe(self) -> dict:
        return {"postures": list(self.postures), "jitter_deg": self.jitter_deg,
                "lights": {f.name: getattr(self.lights, f.name) for f in fields(self.lights)},
                "physics": {f.name: getattr(self.physics, f.name) for f in fields(self.physics)
                            if f.name not in (("friction",) if self.water else ("density",))}}


def _rng(stream: str, seed: int, *more: int) -> np.random.Generator:
    if stream not in STREAMS:
        raise ValueError(f"unknown seed stream {stream!r}; streams: {', '.join(STREAMS)}")
    return np.random.default_rng(np.random.SeedSequence([STREAMS[stream], int(seed), *map(int, more)]))


def _light(lt: Lights, rng, duration_s: float) -> np.ndarray:
    if lt.kind == "far":
        return L.fixed(10.0, 0.0)
    d = rng.uniform(*lt.distance)
    b = np.deg2rad(rng.uniform(*lt.bearing))
    x, y = d * np.cos(b), d * np.sin(b)
    if lt.kind == "placed":
        return L.fixed(x, y)
    if lt.kind != "moving":
        raise ValueError(f"unknown light kind {lt.kind!r} (far, placed, moving)")
    v = rng.uniform(*lt.speed)
    path = lt.paths[rng.integers(len(lt.paths))]
    if path == "line":
        a = rng.uniform(0, 2 * np.pi)
        return L.line(x, y, v * np.cos(a), v * np.sin(a))
    if path == "circle":  # about the dog's start, through the drawn point, either way round
        return L.circle(0.0, 0.0, d, v / d * rng.choice([-1.0, 1.0]), b)
    pts, p = [(x, y)], np.array([x, y])
    for _ in range(3):  # legs of a quarter of the path each, in random directions, kept within 3 m
        a = rng.uniform(0, 2 * np.pi)
        p = p + v * duration_s / 4 * np.array([np.cos(a), np.sin(a)])
        p *= min(1.0, 3.0 / max(np.linalg.norm(p), 1e-9))
        pts.append(tuple(p))
    return L.waypoints(pts, v)


def draw(task, n: int, seed: int = 0, stream: str = "test", generation: int | None = None,
         physics: Physics | None = None) -> tuple:
    """``n`` starts (tasks.Condition) from ``task.starts``, keyed by (stream, seed[, generation]):
    the same key gives the same starts, different streams never share a draw. ``physics``
    replaces the task's variation ranges (``Physics.scaled``, ``NO_PHYSICS``)."""
    if n < 1:
        raise ValueError(f"need at least one start, got {n}")
    dist = task.starts
    ph = physics or dist.physics
    rng = _rng(stream, seed, *(() if generation is None else (generation,)))
    out = []
    for _ in range(int(n)):
        posture = dist.postures[rng.integers(len(dist.postures))]
        yaw = float(rng.uniform(0.0, 360.0))
        row = _light(dist.lights, rng, task.duration_s)
        u = rng.uniform(size=6)
        friction = 1.0 if dist.water else float(ph.friction[0] + u[0] * (ph.friction[1] - ph.friction[0]))
        density = float(ph.density[0] + u[3] * (ph.density[1] - ph.density[0])) if dist.water else 0.0
        push = ()
        if ph.push > 0:
            t0 = task.duration_s * (0.25 + 0.5 * u[4])
            f, a = ph.push * rng.uniform(), 2 * np.pi * u[5]
            push = (round(t0, 3), ph.push_s, float(f * np.cos(a)), float(f * np.sin(a)))
        seed = int(rng.integers(2**31))
        noise = float(ph.noise * np.random.default_rng([seed, 11]).uniform())  # its own stream: the rest as before
        out.append(Condition(posture, yaw, tuple(float(x) for x in row), dist.jitter_deg, seed,
                             friction=friction,
                             mass_scale=float(ph.mass[0] + u[1] * (ph.mass[1] - ph.mass[0])),
                             motor_strength=dist.servo_strength
                             * float(ph.motor[0] + u[2] * (ph.motor[1] - ph.motor[0])),
                             water_density=density, push=push, sensor_noise=noise))
    return tuple(out)


def sensor_noise(cond, n_control: int, n_inputs: int) -> np.ndarray:
    """(n_control, n_inputs): the noise a start adds to the network's inputs at each control period,
    N(0, cond.sensor_noise), drawn from the start's own seed (the same in every engine)."""
    if cond.sensor_noise <= 0:
        return np.zeros((n_control, n_inputs))
    return cond.sensor_noise * np.random.default_rng([int(cond.seed), 7]).standard_normal((n_control, n_inputs))


def nudged(conds, rad: float = 1e-6, seed: int = 0) -> tuple:
    """The same starts with every joint angle moved by +-``rad`` more (signs drawn from ``seed``): a
    rounding-sized change, standing in for another CPU's rounding of the same start."""
    return tuple(replace(c, nudge_rad=float(rad), nudge_seed=int(seed) + k) for k, c in enumerate(conds))


def wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple:
    """The Wilson score interval (95% by default) of a proportion k / n."""
    if n <= 0:
        return (0.0, 1.0)
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (float(max(0.0, mid - half)), float(min(1.0, mid + half)))


def rate(successes) -> dict:
    """{"success_rate", "success_ci" (Wilson 95%), "successes", "starts"} of a list of booleans."""
    s = [bool(x) for x in successes]
    k, n = sum(s), len(s)
    return {"success_rate": k / n if n else float("nan"), "success_ci": list(wilson(k, n)), "successes": k,
            "starts": n}


def least_successes(rate_measured: float, n_measured: int, n: int, alpha: float = 1e-3) -> int:
    """The fewest successes out of ``n`` fresh starts that a behaviour measured at ``rate_measured``
    on ``n_measured`` starts should clear: the ``alpha`` quantile of Binomial(n, p) at p the lower
    end of the measured rate's Wilson interval, and at most n - 1 (no single start can fail a check)."""
    from scipy import stats

    lo = wilson(int(round(rate_measured * n_measured)), n_measured)[0]
    k = int(stats.binom.ppf(alpha, n, lo))
    # ppf gives the smallest k with P(X <= k) >= alpha; P(X < k) <= alpha holds for that k
    return max(0, min(k, n - 1))


def fmt_rate(r: dict) -> str:
    lo, hi = r["success_ci"]
    return f"{100 * r['success_rate']:.0f}% ({r['successes']}/{r['starts']}; 95% CI {100 * lo:.0f}-{100 * hi:.0f}%)"
