"""Evaluate a population on a task: every individual on every condition, as worlds of one batch.

World ``p * n_conditions + c`` runs individual p on condition c. All arrays are allocated once at
the largest batch the optimiser asks for; smaller batches are padded (the padding is simulated and
discarded). Fitness accumulates on the device; only the final rows come back to the host.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

import tiphys
from dog.controller import N_IN, ControllerSpec
from dog.cpg import CPGParams
from dog.worlds import DogWorlds
from tiphys.runtime import hostmem
from tiphys.runtime.launch import BoundKernel

from .config import EvolveConfig
from .fitness import STOOD_HEIGHT_MM, STOOD_TILT
from .kernels import (
    A_AFLOAT,
    A_DOWN_S,
    A_FELL,
    A_FIT,
    A_LAST_D,
    A_MIN_D,
    A_N,
    A_STEPS,
    A_STOOD,
    A_STOOD_N,
    A_STOOD_T,
    A_SUM_D,
    KIND_F1,
    KIND_F2,
    KIND_F3,
    kernel_accumulate,
)
from .racing import RacingEvaluator
from .starts import draw, sensor_noise
from .tasks import Task, get_task, with_cpg_feedback, with_servo_strength, world_light

KINDS = {"F1": KIND_F1, "F2": KIND_F2, "F3": KIND_F3}


class Evaluator:
    def __init__(self, task: Task, max_individuals: int, spec: ControllerSpec | None = None,
                 conditions="train", f1_tilt_weight: float | None = None, worlds_options: dict | None = None,
                 f3_head_penalty: float | None = None, f1_stood_bonus: float = 0.0,
                 f1_stood_ramp: bool = False, f2_stood_bonus: float = 0.0, f1_calm_spin: float = 0.0,
                 pause_down_s: float = 0.0, f1_bonus_tilt: float = 0.0, f1_bonus_height: float = 0.0,
                 f1_bonus_posture: float = 0.0):
        """``conditions``: "train", "evaluate", or a tuple of tasks.Condition; ``f1_tilt_weight``: the
        documented F1 shaping option (1 = the report's F1; None = the task's default);
        ``f3_head_penalty``: the documented F3 shaping option (0 = the report's F3; None = the task's
        default); ``f1_stood_bonus``: the documented F1 bonus per step stood (0 = the report's F1),
        growing over the episode (2 t / T) with ``f1_stood_ramp``; ``f2_stood_bonus``: the same
        subtracted from F2 per step stood (0 = the report's F2; a composition's ``stood_bonus``);
        ``f1_calm_spin`` (rad/s, 0 = off): F1's bonus counts only while the torso turns slower;
        ``f1_bonus_tilt``, ``f1_bonus_height`` (m): F1's bonus asks for these stricter thresholds than
        eqs. 8-9 (0: the equations' own); ``f1_bonus_posture`` (0-1, 0 = off): the bonus times 1 - it x
        the mean square distance of the network's target outputs from the neutral posture's;
        ``worlds_options``: passed to DogWorlds (``cpg``, ``timestep``, ``sim_options``), for ablations;
        ``pause_down_s`` (s, 0 = off): on land, with every start standing, a world that has been
        fallen that long is decided and paused (no longer simulated; kernels.kernel_accumulate)."""
        self.f1_tilt_weight = float(task.f1_tilt_weight if f1_tilt_weight is None else f1_tilt_weight)
        self.f3_head_penalty = float(task.f3_head_penalty if f3_head_penalty is None else f3_head_penalty)
        self.f1_stood_bonus = float(f1_stood_bonus)
        self.f1_stood_ramp = bool(f1_stood_ramp)
        self.f2_stood_bonus = float(f2_stood_bonus)
        self.f1_calm_spin = float(f1_calm_spin)
        self.f1_bonus_tilt = float(f1_bonus_tilt) or STOOD_TILT
        self.f1_bonus_height_mm = 1000.0 * float(f1_bonus_height) or STOOD_HEIGHT_MM
        self.f1_bonus_posture = float(f1_bonus_posture)
        self.pause_down_s = float(pause_down_s)
        self.task = task
        conds = {"train": task.train, "evaluate": task.evaluate}.get(conditions, conditions)
        self.n_cond = len(conds)
        self.max_individuals = int(max_individuals)
        W = self.max_individuals * self.n_cond
        self.water = tiphys.Water() if task.env == "water" else None
        opts = {"cpg": CPGParams(gait=task.gait, feedback=task.cpg_feedback), **(worlds_options or {})}
        self.worlds = DogWorlds(W, spec, water=self.water, control_dt=task.control_dt, gait=task.gait, **opts)
        self.spec = self.worlds.spec
        self.n_control = int(round(task.duration_s / task.control_dt))
        self._np = self.worlds.np_dtype
        self.acc = hostmem.new(tiphys.runtime.backend.real_dtype(), (W, A_N))
        self._accumulate = None  # the fitness kernel bound to its arrays, at the first run
        self.head = self.worlds.model.body("head")
        m = self.worlds.model
        g = m.geom_names.index("head")
        if m.geom_body[g] != self.head or np.any(m.geom_pos[g] != 0) or np.any(m.geom_quat[g] != [1, 0, 0, 0]):
            raise ValueError("the dog's head ellipsoid must be centred on the head body (afloat test)")
        self.head_axes = tuple(float(x) for x in m.geom_size[g])
        self._physical = False  # whether the worlds' physics was last set away from the model's own
        self._noisy = False  # whether the last run added sensor noise
        self.redraw_seed = None  # set (to the run's seed) for a fresh draw of training starts per generation
        self.set_conditions(conds)
        self.steps_done = 0

    def set_conditions(self, conds) -> None:
        """Refill every world's start (posture, heading, light, jitter, physics) from ``conds``, as
        many as the evaluator was built for (a fresh draw of starts each generation)."""
        conds = tuple(conds)
        if len(conds) != self.n_cond:
            raise ValueError(f"set_conditions: {len(conds)} conditions for an evaluator built for {self.n_cond}")
        self.conds = conds
        lights = np.array([world_light(c.light, c.yaw_deg) for c in conds])
        self.worlds.set_lights(np.tile(lights, (self.max_individuals, 1)))
        self.yaw = np.tile([c.yaw_deg for c in conds], self.max_individuals)
        # one start posture per condition; a training set may mix them (stand-up also trains from
        # standing, so that keeping balance is selected for, see tasks.py)
        self.postures = [c.posture for c in conds] * self.max_individuals
        # a fall counts only after standing (acc's stood time) for F1 and for any start not standing
        self.fall_after_stand = int(self.task.fitness == "F1" or any(c.posture != "stand" for c in conds))
        self.jitter = np.tile(joint_offsets(self.worlds.model, conds), (self.max_individuals, 1))
        self.physics = {k: np.tile([float(getattr(c, k)) for c in conds], self.max_individuals)
                        for k in ("friction", "mass_scale", "motor_strength", "water_density")}
        if self.water is not None:
            self.physics["water_density"] = np.where(self.physics["water_density"] > 0,
                                                     self.physics["water_density"], self.water.density)
        self._pushes = _pushes(conds, self.task.control_dt, self.n_control, self.worlds.model.nbody,
                               self.worlds.model.body("torso_front"))
        n_in = N_IN  # every sensor's noise, whichever the network reads
        self._noise = np.stack([sensor_noise(c, self.n_control, n_in) for c in conds]).astype(self._np) \
            if any(c.sensor_noise > 0 for c in conds) else None

    def apply_physics(self, scale: dict | None = None) -> None:
        """Give every world its start's physics (ground friction, masses, servo strength, water
        density), each multiplied by ``scale[name]`` (per world) where given (ablations); the
        model's own physics where every start has it and nothing is scaled."""
        ph = {k: v * np.asarray((scale or {}).get(k, 1.0)) for k, v in self.physics.items()}
        varied = bool(scale) or any(np.any(ph[k] != 1.0) for k in ("friction", "mass_scale", "motor_strength")) \
            or (self.water is not None and np.any(ph["water_density"] != self.water.density))
        if not varied and not self._physical:
            return
        sim, m = self.worlds.sim, self.worlds.model
        ms = ph["motor_strength"]
        sim.set_world_params(friction=ph["friction"], mass_scale=ph["mass_scale"],
                             actuator_kp=ms[:, None] * m.act_kp[None], actuator_force_scale=ms)
        if self.water is not None:
            sim.set_fluid_params(density=ph["water_density"])
        self._physical = varied

    def run(self, genomes, on_step=None, hooks=None) -> np.ndarray:
        """Simulate one episode for up to max_individuals genomes; returns the acc rows (W, A_N).
        ``on_step(evaluator)``, if given, is called after every control period (for recordings);
        ``hooks`` (e.g. a composition) has ``start(ev)``, ``before(ev)`` (before each control period)
        and ``after_control(worlds)`` (between the controller and the physics)."""
        G = np.asarray(genomes, float)
        n = len(G)
        if n > self.max_individuals:
            raise ValueError(f"evaluate: {n} genomes but the evaluator was built for {self.max_individuals}")
        pad = pad_batch(G, self.max_individuals)
        self.worlds.set_genomes(np.repeat(pad, self.n_cond, axis=0))
        height = 0.0 if self.water is not None else None
        self.worlds.reset(self.postures, yaw_deg=self.yaw, height=height)
        if np.any(self.jitter):
            self.worlds.sim.set_qpos(self.worlds.sim.qpos() + self.jitter)
        self.start_q = self.worlds.sim.qpos()
        self.apply_physics()
        if self._noise is None and self._noisy:
            self.worlds.set_sensor_noise(np.zeros((self.worlds.n_worlds, N_IN)))
        self._noisy = self._noise is not None
        a = np.zeros((len(pad) * self.n_cond, A_N))
        a[:, A_STOOD_T] = -1.0
        a[:, A_MIN_D] = 1e9
        hostmem.from_numpy(self.acc, a.astype(self._np))
        kind = KINDS[self.task.fitness]
        bonus = {KIND_F1: self.f1_stood_bonus, KIND_F2: self.f2_stood_bonus}.get(kind, 0.0)
        level = 0.0 if self.water is None else self.water.level
        d, wa = self.worlds.sim.device_arrays(), self.worlds.device_arrays()
        if hooks is not None:
            hooks.start(self)
        scalars = [kind, self.fall_after_stand, 0.0, level, self.head, *self.head_axes, self.f1_tilt_weight,
                   self.f3_head_penalty, bonus, self.task.duration_s if self.f1_stood_ramp and kind == KIND_F1 else 0.0,
                   self.f1_calm_spin if kind == KIND_F1 else 0.0, self.f1_bonus_tilt, self.f1_bonus_height_mm,
                   self.f1_bonus_posture, self.pausing(), self.task.control_dt]
        if self._accumulate is None:  # the arrays are fixed from construction on: bind them once
            self._accumulate = BoundKernel(kernel_accumulate, (
                *scalars, wa["dmap"], wa["sens"], wa["raw"], d["qvel"], d["xpos"], d["xmat"], wa["lightpos"], self.acc,
                d["failed"]))
        for _ in range(self.n_control):
            scalars[2] = self.worlds.time  # the time at the start of the period, when the sensors were read
            if hooks is not None:
                hooks.before(self)
            k = int(round(scalars[2] / self.task.control_dt))
            if self._pushes is not None and k in self._pushes:
                self.worlds.sim.set_xfrc_applied(np.tile(self._pushes[k], (self.max_individuals, 1, 1)))
            if self._noise is not None:
                self.worlds.set_sensor_noise(np.tile(self._noise[:, min(k, self.n_control - 1)],
                                                     (self.max_individuals, 1)))
            self.worlds.control_step(None if hooks is None else hooks.after_control)
            self._accumulate(*scalars)
            if on_step is not None:
                on_step(self)
        acc = hostmem.to_numpy(self.acc).astype(float)
        self.steps_done += self.worlds.physics_per_control * self.live_periods(acc)
        return acc[: n * self.n_cond]

    def live_periods(self, acc) -> int:
        """Control periods simulated in the last run, over every world: a paused world's periods
        after its pause are not (it paused once down for ``pausing()`` s, its down time counting on)."""
        paused = self.worlds.sim.paused()
        after = np.rint((acc[paused, A_DOWN_S] - self.pausing()) / self.task.control_dt)
        return int(self.n_control * len(acc) - np.clip(after, 0, self.n_control).sum())

    def pausing(self) -> float:
        """The fall length (s) after which a world is paused in this evaluation: ``pause_down_s`` on
        land where every start stands (a dog that has lain that long is decided; one that starts
        lying may yet get up), else 0 (never)."""
        standing = self.water is None and all(c.posture == "stand" for c in self.conds)
        return self.pause_down_s if standing else 0.0

    def evaluate(self, genomes, generation: int | None = None) -> np.ndarray:
        """Fitness (minimisation form) per genome: the mean over conditions; NaN if a world diverged.
        With ``generation`` and ``redraw_seed`` set (train_starts), the conditions are that
        generation's fresh draw of the training stream first."""
        if generation is not None and self.redraw_seed is not None:
            self.set_conditions(draw(self.task, self.n_cond, self.redraw_seed, "train", generation))
        n = len(genomes)
        acc = self.run(genomes)
        failed = self.worlds.sim.failed()[: n * self.n_cond]
        fit = np.where(failed, np.nan, acc[:, A_FIT]).reshape(n, self.n_cond)
        return fit.mean(axis=1)

    def outcomes(self, genomes, on_step=None) -> list:
        """Run once and return the outcome metrics of every (genome, condition) episode
        (``on_step`` as in run)."""
        n = len(genomes)
        acc = self.run(genomes, on_step=on_step)
        q = self.worlds.sim.qpos()
        failed = self.worlds.sim.failed()
        return [outcome(self.task, acc[w], self.start_q[w], q[w], failed[w]) for w in range(n * self.n_cond)]


def pad_batch(G: np.ndarray, n: int) -> np.ndarray:
    """(n, ...) rows: G's, then copies of its first row (padding a batch allocated for n)."""
    return np.concatenate([G, np.repeat(G[:1], n - len(G), axis=0)]) if len(G) < n else G


def run_task(cfg: EvolveConfig) -> Task:
    """The task an evolution with ``cfg`` runs (its episode length overridden by ``episode_s``, its
    dog's servos scaled by ``motor_strength``, its CPG's load feedback ``cpg_feedback``)."""
    task = with_cpg_feedback(with_servo_strength(get_task(cfg.task), cfg.motor_strength), cfg.cpg_feedback)
    return task if cfg.episode_s is None else replace(task, duration_s=float(cfg.episode_s))


def build_evaluator(cfg: EvolveConfig, n_individuals: int, conditions="train"):
    """The Evaluator an evolution with ``cfg`` uses, for ``n_individuals`` genomes per batch (on
    drawn training starts with ``race_starts``, a racing.RacingEvaluator over two of them)."""
    task = run_task(cfg)
    drawn = isinstance(conditions, str) and conditions == "train" and cfg.train_starts > 0
    if drawn and cfg.train_postures:  # the training draw's postures only (run.py's validation keeps the task's)
        task = replace(task, starts=replace(task.starts, postures=cfg.train_postures))

    def make(n, conds):
        return Evaluator(task, n, cfg.controller, conditions=conds,
                         f1_tilt_weight=cfg.f1_tilt_weight, f3_head_penalty=cfg.f3_head_penalty,
                         f1_stood_bonus=cfg.f1_stood_bonus, f1_stood_ramp=cfg.f1_stood_ramp,
                         f1_calm_spin=cfg.f1_calm_spin, pause_down_s=cfg.pause_down_s,
                         f1_bonus_tilt=cfg.f1_bonus_tilt, f1_bonus_height=cfg.f1_bonus_height,
                         f1_bonus_posture=cfg.f1_bonus_posture,
                         worlds_options=None if cfg.timestep == 0.002 else {"timestep": cfg.timestep})

    if drawn and cfg.race_starts:
        return RacingEvaluator(task, cfg, n_individuals, make)
    if drawn:
        conditions = draw(task, cfg.train_starts, cfg.seed, "train", generation=0)
    ev = make(n_individuals, conditions)
    if drawn:
        ev.redraw_seed = cfg.seed
    return ev


def joint_offsets(model, conds) -> np.ndarray:
    """(n_conditions, nq) start perturbations: each condition's hinge angles plus N(0, jitter_deg),
    drawn from its own seed, clipped to the joint ranges by a margin of one degree."""
    from tiphys.layout import JNT_HINGE

    out = np.zeros((len(conds), model.nq))
    hinges = np.flatnonzero(model.jnt_type == JNT_HINGE)
    adr = model.jnt_qposadr[hinges]
    key = {c.posture: model.keyframe(c.posture)["qpos"] for c in conds}
    for k, c in enumerate(conds):
        if c.jitter_deg > 0:
            d = np.random.default_rng(c.seed).normal(0.0, np.deg2rad(c.jitter_deg), len(hinges))
            lo, hi = model.jnt_range[hinges, 0] + 0.0175, model.jnt_range[hinges, 1] - 0.0175
            q = key[c.posture][adr]
            out[k, adr] = np.clip(q + d, np.minimum(lo, q), np.maximum(hi, q)) - q
        if c.nudge_rad > 0:
            out[k, adr] += c.nudge_rad * np.random.default_rng(c.nudge_seed).choice([-1.0, 1.0], len(hinges))
    return out


def _pushes(conds, control_dt: float, n_control: int, nbody: int, body: int):
    """{control period: (n_conditions, nbody, 6) applied forces} at every period where some start's
    push starts or ends (the force holds in between), or None when no start is pushed."""
    if not any(c.push for c in conds):
        return None
    events = {}
    for j, c in enumerate(conds):
        if c.push:
            t0, dur, fx, fy = c.push
            k0 = int(round(t0 / control_dt))
            k1 = k0 + max(1, int(round(dur / control_dt)))
            events.setdefault(k0, []).append((j, (fx, fy)))
            events.setdefault(k1, []).append((j, (0.0, 0.0)))
    out, now = {}, np.zeros((len(conds), nbody, 6))
    for k in sorted(events):
        for j, (fx, fy) in events[k]:
            now[j, body, 0:2] = fx, fy
        if k < n_control:
            out[k] = now.copy()
    return out


def _yaw(q):
    w, x, y, z = q[3:7]
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def outcome(task, a, q0, q1, failed) -> dict:
    steps = max(a[A_STEPS], 1.0)
    disp = q1[:2] - q0[:2]
    yaw0 = _yaw(q0)
    dyaw = (np.rad2deg(_yaw(q1) - yaw0) + 180.0) % 360.0 - 180.0
    m = {"fitness": float(a[A_FIT]), "duration_s": task.duration_s, "fell": bool(a[A_FELL] > 0 or failed),
         "stood": bool(a[A_STOOD] > 0), "time_to_stand_s": None if a[A_STOOD_T] < 0 else float(a[A_STOOD_T]),
         "final_distance": float(a[A_LAST_D]), "min_distance": float(a[A_MIN_D]),
         "mean_distance": float(a[A_SUM_D] / steps), "distance": float(np.linalg.norm(disp)),
         "forward": float(disp @ np.array([np.cos(yaw0), np.sin(yaw0)])), "heading_change_deg": float(dyaw),
         "afloat": float(a[A_AFLOAT] / steps), "diverged": bool(failed),
         # of the control periods since it first stood, the fraction in which eqs. 8-9 held
         "stood_fraction": None if a[A_STOOD_T] < 0 else
         float(a[A_STOOD_N] / max(steps - round(a[A_STOOD_T] / task.control_dt), 1.0))}
    m["success"] = task.success(m) and not failed
    return m
