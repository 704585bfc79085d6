"""Transfer to MuJoCo: the same controller, as a numpy reference of the device's sensors, network and
CPG, drives the dog exported as MJCF in MuJoCo, on the same drawn starts, so that a user can see
whether a land behaviour is physics that transfers or an artefact of one engine.

    outcomes = run_mujoco(task, spec, genome, starts)        # one outcome dict per start

The reference follows ``dog.kernels`` term by term (tests/evolution/test_transfer.py checks it
against the device on the same states); the outcome metrics follow ``evolution.kernels``. MuJoCo
uses its own contact model (soft constraints, Newton solver) on the exported bodies, masses, joint
ranges and servos; water has no MuJoCo counterpart here, so only land tasks transfer.
"""

from __future__ import annotations

import tempfile
import warnings

import numpy as np

from dog import controller as C
from dog.build import build_dog
from dog.cpg import CPG, GAIT_PHASES, CPGParams
from dog.kernels import DM_LEG_A, DM_LEG_Q, DM_NECK_A, DM_PAW_G, DM_TORSO_A
from dog.light import position
from dog.spec import LEGS

from . import fitness as F
from .evaluate import joint_offsets, outcome
from .kernels import (
    A_AFLOAT,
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
)
from .starts import sensor_noise
from .tasks import world_light

HALF_PI = 1.5707963268


def sensors(t: float, light_row, qpos, torso_pos, torso_R, feet, cpg_y, leg_q, water: float = 0.0):
    """(N_IN,) the controller's inputs, as dog.kernels.func_sensors computes them: ``light_row`` in
    world coordinates, ``torso_R`` (3, 3) the torso's rotation, ``feet`` (4,) 0/1 paw contacts with
    the ground, ``cpg_y`` (4,), ``leg_q`` (16,) the leg joints' qpos addresses."""
    s = np.zeros(C.N_IN)
    lp = position(np.asarray(light_row, float), t)
    dx, dy = lp[0] - torso_pos[0], lp[1] - torso_pos[1]
    dist = np.hypot(dx, dy)
    hx, hy = torso_R[0, 0], torso_R[1, 0]
    bearing = np.arctan2(hx * dy - hy * dx, hx * dx + hy * dy)
    inten = 1.0 / (1.0 + dist * dist)
    s[C.IN_LIGHT:C.IN_LIGHT + 5] = (min(dist / 5.0, 1.0), np.cos(bearing), np.sin(bearing),
                                    inten * max(0.0, np.cos(bearing - np.pi / 4)),
                                    inten * max(0.0, np.cos(bearing + np.pi / 4)))
    roll = np.arctan2(torso_R[2, 1], torso_R[2, 2])
    pitch = np.arcsin(np.clip(torso_R[2, 0], -1.0, 1.0))
    s[C.IN_TILT:C.IN_TILT + 4] = np.cos(roll), np.cos(pitch), roll / HALF_PI, pitch / HALF_PI
    s[C.IN_HEIGHT] = torso_pos[2] / 0.3
    s[C.IN_WATER] = water
    s[C.IN_JOINTS:C.IN_JOINTS + 16] = np.asarray(qpos)[leg_q] / HALF_PI
    s[C.IN_FEET:C.IN_FEET + 4] = feet
    s[C.IN_CPG:C.IN_CPG + 4] = cpg_y
    return s, lp


class NumpyController:
    """One dog's controller on the host: sensors -> ANN -> CPG (RK4) -> servo targets, as
    dog.kernels.kernel_control. ``dmap`` is dog.worlds.dog_index_map of the model."""

    def __init__(self, spec: C.ControllerSpec, genome, dmap, gait: str, control_dt: float = 0.02,
                 cpg: CPGParams | None = None):
        self.spec, self.genome = spec, np.asarray(genome, float)
        self.dmap = np.asarray(dmap)
        self.nu = int(self.dmap[DM_LEG_A:DM_PAW_G].max()) + 1
        self.dt = control_dt
        self.cpg = CPG(1, cpg or CPGParams(gait=gait))
        self.reset()

    def reset(self, r: float = 0.1) -> None:
        """The CPG on its limit cycle at the gait's phases with radius ``r`` (as DogWorlds.reset)."""
        th = -2 * np.pi * np.asarray(GAIT_PHASES[self.cpg.p.gait])
        self.cpg.x, self.cpg.y = r * np.cos(th)[None], r * np.sin(th)[None]

    def control(self, s, noise=0.0) -> np.ndarray:
        """The servo targets (nu,) for inputs ``s`` (sensors()) with ``noise`` added to the network's
        inputs, advancing the CPG one period."""
        raw = C.ann_forward(self.spec, self.genome, s + noise)
        mu, wst, wsw, _, _ = C.map_outputs(raw)
        self.cpg.step(self.dt, mu[None], wst, wsw, s[C.IN_FEET:C.IN_FEET + 4][None])
        x, y = self.cpg.x[0], self.cpg.y[0]
        dm = self.dmap
        ctrl = np.zeros(self.nu)
        lift = self.cpg.p.lift
        for leg in range(4):
            flex = 1.0 if leg < 2 else -1.0
            swing = lift * max(0.0, -y[leg])
            a = dm[DM_LEG_A + 4 * leg: DM_LEG_A + 4 * leg + 4]
            ctrl[a[0]] = np.deg2rad(30.0) * raw[C.OUT_ABD + leg]
            ctrl[a[1]] = np.deg2rad(60.0) * raw[C.OUT_OFFSET + leg] + x[leg]
            ctrl[a[2]] = flex * swing
            ctrl[a[3]] = -0.5 * flex * swing
        ctrl[dm[DM_TORSO_A:DM_TORSO_A + 3]] = np.deg2rad(45.0) * raw[C.OUT_TORSO:C.OUT_TORSO + 3]
        ctrl[dm[DM_NECK_A:DM_NECK_A + 3]] = np.deg2rad([5.0, 50.0, 30.0]) * raw[C.OUT_NECK:C.OUT_NECK + 3]
        return ctrl


def _mujoco_model(model, physics: dict):
    import mujoco

    from tiphys.mjcf_export import save_mjcf

    with tempfile.TemporaryDirectory() as d:
        path = save_mjcf(model, d, "dog")
        mm = mujoco.MjModel.from_xml_path(path)
    if physics.get("timestep"):
        mm.opt.timestep = float(physics["timestep"])
    it = physics.get("sim_options", {}).get("iterations")
    if it:
        mm.opt.iterations = max(int(mm.opt.iterations), int(it))
    return mm


def run_mujoco(task, spec, genome, conds, physics: dict | None = None) -> list:
    """Every start of ``conds`` run once in MuJoCo with the numpy controller; returns the outcome
    metrics per start (evaluate.outcome's keys). ``physics``: measure.PHYSICS options (timestep)."""
    import mujoco

    from dog.worlds import dog_index_map
    from tiphys.rotations import quat_mul

    if task.env != "land":
        raise ValueError(f"--engine mujoco runs land tasks only; {task.name} is in water (MuJoCo has no "
                         f"per-triangle water model here)")
    physics = physics or {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = build_dog(ground=True, timestep=float(physics.get("timestep", 0.002)))
    mm = _mujoco_model(model, physics)
    d = mujoco.MjData(mm)
    dm = dog_index_map(model)
    torso = mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_BODY, "torso_front")
    paws = [mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_GEOM, f"{leg}_paw") for leg in LEGS]
    world_geoms = set(np.flatnonzero(mm.geom_bodyid == 0).tolist())
    base = {k: getattr(mm, k).copy() for k in ("geom_friction", "body_mass", "body_inertia", "actuator_gainprm",
                                               "actuator_biasprm", "actuator_forcerange")}
    jit = joint_offsets(model, conds)
    n_sub = max(1, int(round(task.control_dt / mm.opt.timestep)))
    n_control = int(round(task.duration_s / task.control_dt))
    fall_after_stand = task.fitness == "F1" or any(c.posture != "stand" for c in conds)
    out = []
    for k, c in enumerate(conds):
        for name, v in base.items():
            getattr(mm, name)[:] = v
        mm.geom_friction[:, 0] *= c.friction
        mm.body_mass[:] *= c.mass_scale
        mm.body_inertia[:] *= c.mass_scale
        mm.actuator_gainprm[:, 0] *= c.motor_strength
        mm.actuator_biasprm[:, 1] *= c.motor_strength
        mm.actuator_forcerange[:] *= c.motor_strength
        mujoco.mj_resetData(mm, d)
        key = model.keyframe(c.posture)
        q = np.array(key["qpos"], float)
        yaw = np.deg2rad(c.yaw_deg)
        q[3:7] = quat_mul([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)], q[3:7])
        d.qpos[:] = q + jit[k]
        d.ctrl[:] = key["ctrl"]
        mujoco.mj_forward(mm, d)
        q0 = d.qpos.copy()
        ctl = NumpyController(spec, genome, dm, task.gait, task.control_dt,
                              CPGParams(gait=task.gait, feedback=task.cpg_feedback))
        noise = sensor_noise(c, n_control, C.N_IN)
        light_row = world_light(c.light, c.yaw_deg)
        acc = np.zeros(A_N)
        acc[A_STOOD_T], acc[A_MIN_D] = -1.0, 1e9
        t, failed = 0.0, False
        for step in range(n_control):
            feet = np.zeros(4)
            for i in range(d.ncon):
                g1, g2 = d.contact[i].geom1, d.contact[i].geom2
                for leg, p in enumerate(paws):
                    if (g1 == p and g2 in world_geoms) or (g2 == p and g1 in world_geoms):
                        feet[leg] = 1.0
            R = d.xmat[torso].reshape(3, 3)
            s, lp = sensors(t, light_row, d.qpos, d.xpos[torso].copy(), R, feet, ctl.cpg.y[0],
                            dm[DM_LEG_Q:DM_LEG_Q + 16])
            d.ctrl[:] = ctl.control(s, noise[step])
            if c.push:
                t0, dur, fx, fy = c.push
                k0 = int(round(t0 / task.control_dt))
                on = k0 <= step < k0 + max(1, int(round(dur / task.control_dt)))
                d.xfrc_applied[torso, :2] = (fx, fy) if on else (0.0, 0.0)
            mujoco.mj_step(mm, d, nstep=n_sub)
            t += n_sub * mm.opt.timestep
            if not np.all(np.isfinite(d.qpos)):
                failed = True
                break
            _accumulate(acc, s, lp, d.xpos[torso], t - n_sub * mm.opt.timestep, fall_after_stand)
        out.append(outcome(task, acc, q0, d.qpos.copy(), failed))
    for name, v in base.items():
        getattr(mm, name)[:] = v
    return out


def _accumulate(acc, s, lp, torso_pos, t, fall_after_stand) -> None:
    """One control period's outcome terms, as evolution.kernels.kernel_accumulate (fitness aside)."""
    h = s[C.IN_HEIGHT] * 0.3
    sx, sz = s[C.IN_TILT], s[C.IN_TILT + 1]
    d = np.hypot(lp[0] - torso_pos[0], lp[1] - torso_pos[1])
    stood = 1.0 if (1000.0 * h > F.STOOD_HEIGHT_MM and sx + sz > F.STOOD_TILT) else 0.0
    fall = 1.0 if sx + sz < F.FALLEN_TILT else 0.0
    acc[A_FIT] = np.nan  # the fitness is the device's; transfer compares outcomes
    acc[A_STEPS] += 1.0
    acc[A_STOOD] = stood
    acc[A_STOOD_N] += stood
    if stood and acc[A_STOOD_T] < 0:
        acc[A_STOOD_T] = t
    if fall_after_stand and acc[A_STOOD_T] < 0:
        fall = 0.0
    acc[A_FELL] = max(acc[A_FELL], fall)
    acc[A_MIN_D] = min(acc[A_MIN_D], d)
    acc[A_LAST_D] = d
    acc[A_SUM_D] += d
    acc[A_AFLOAT] += 1.0
