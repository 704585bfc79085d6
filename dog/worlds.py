"""DogWorlds: a population of dogs stepping in one Simulator, with the controller on the device.

    worlds = DogWorlds(n_worlds=64, water=None)
    worlds.set_genomes(G)            # (64, genome_length)
    worlds.set_lights(light.fixed(2.0, 0.0))
    worlds.reset("stand")
    worlds.run(250)                  # 250 control periods (5 s at 50 Hz): no numpy round trip
"""

from __future__ import annotations

import warnings

import numpy as np
import taichi as ti

import tiphys
from tiphys.rotations import quat_mul
from tiphys.runtime import hostmem
from tiphys.runtime.launch import BoundKernel

from . import controller as C
from .build import build_dog
from .cpg import GAIT_PHASES, CPGParams, coupling_terms
from .kernels import (
    CF_ALPHA,
    CF_B,
    CF_BETA,
    CF_COUPLING,
    CF_FEEDBACK,
    CF_K,
    CF_LIFT,
    CF_N,
    CF_R,
    CF_ROT,
    CF_SINE,
    DM_N,
    kernel_control,
    kernel_sense,
)
from .light import LIGHT_N, fixed
from .spec import LEGS


def dog_index_map(model) -> np.ndarray:
    """The dmap array of dog.kernels for a dog model (indices by joint, actuator and geom names)."""
    dm = np.zeros(DM_N, np.int32)
    act = {model.jnt_names[model.act_jnt[u]]: u for u in range(model.nu)}
    k = 0
    for leg in LEGS:
        for j in ("root_x", "root_z", "upper_z", "lower_z"):
            name = f"{leg}_{j}"
            dm[k] = model.jnt_qposadr[model.joint(name)]
            dm[16 + k] = act[name]
            k += 1
    for i, ax in enumerate("xyz"):
        dm[32 + i] = act[f"torso_{ax}"]
        dm[35 + i] = act[f"neck_{ax}"]
    for i, leg in enumerate(LEGS):
        dm[38 + i] = model.geom(f"{leg}_paw")
    dm[42] = model.body("torso_front")
    return dm


# The dog's solver settings: 10 PGS iterations (the engine's default is 30). Measured: a standing
# dog on its neutral walk for 4 s (4 headings) ends within 1 mm of height and 3 mm of travel of the
# 30-iteration run, 5 iterations differ by 1 cm; a land step is about 27% faster (docs/performance.md).
DOG_SOLVER = {"iterations": 10}


class DogWorlds:
    """``n_worlds`` dogs, a controller per world; all arrays allocated once, refilled between runs."""

    def __init__(self, n_worlds: int, spec: C.ControllerSpec | None = None, water: tiphys.Water | None = None,
                 control_dt: float = 0.02, gait: str = "trot", cpg: CPGParams | None = None, timestep: float = 0.002,
                 sim_options: dict | None = None):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.model = build_dog(ground=water is None, timestep=timestep)
        self.spec = spec or C.ControllerSpec()
        self.sim = tiphys.Simulator(self.model, n_worlds, water=water, **{**DOG_SOLVER, **(sim_options or {})})
        self.n_worlds = n_worlds
        self.control_dt = control_dt
        self.physics_per_control = max(1, int(round(control_dt / self.model.timestep)))
        self.cpg_params = cpg or CPGParams(gait=gait)
        real = tiphys.runtime.backend.real_dtype()
        self._np = np.float32 if real == ti.f32 else np.float64
        W, G = n_worlds, self.spec.genome_length

        def nd(shape, dt=real):
            return hostmem.new(dt, shape)

        self._a = {"genome": nd((W, G)), "act": nd((W, 2, max(self.spec.layers))), "raw": nd((W, C.N_OUT)),
                   "sens": nd((W, C.N_IN)), "noise": nd((W, C.N_IN)), "cpg": nd((W, 8)), "light_f": nd((W, LIGHT_N)),
                   "lightpos": nd((W, 3)), "dmap": nd((DM_N,), ti.i32), "layers": nd((len(self.spec.layers),), ti.i32),
                   "io": nd((C.N_IN + 2 * C.N_OUT,)),
                   "cpg_f": nd((CF_N,))}
        hostmem.fill(self._a["noise"], 0)
        hostmem.from_numpy(self._a["dmap"], dog_index_map(self.model))
        hostmem.from_numpy(self._a["layers"], np.array(self.spec.layers, np.int32))
        hostmem.from_numpy(self._a["io"], self.spec.io_table().astype(self._np))
        hostmem.from_numpy(self._a["cpg_f"], self._cpg_constants().astype(self._np))
        self.use_ann = True
        self.time = 0.0
        self._control_launch = None
        self.set_lights(fixed(2.0, 0.0))

    def _cpg_constants(self) -> np.ndarray:
        p = self.cpg_params
        K, R = coupling_terms(p.gait)
        f = np.zeros(CF_N)
        f[CF_K:CF_K + 16] = K.ravel()
        if R is not None:
            f[CF_R:CF_R + 64] = R.reshape(4, 4, 4).reshape(-1)
            f[CF_ROT] = 1.0
        f[CF_ALPHA], f[CF_BETA], f[CF_B], f[CF_COUPLING] = p.alpha, p.beta, p.b, p.coupling
        f[CF_FEEDBACK] = p.feedback
        f[CF_LIFT] = p.lift
        f[CF_SINE] = 1.0 if p.oscillator == "sine" else 0.0
        return f

    def _read(self, name) -> np.ndarray:
        return hostmem.to_numpy(self._a[name]).astype(float)

    def _put(self, name, a):
        hostmem.from_numpy(self._a[name], np.ascontiguousarray(np.broadcast_to(a, self._a[name].shape), dtype=self._np))

    def set_genomes(self, genomes) -> None:
        """(n_worlds, genome_length) or (genome_length,) for all."""
        g = np.asarray(genomes, float)
        if g.shape[-1] != self.spec.genome_length or not np.all(np.isfinite(g)):
            raise ValueError(f"set_genomes: need finite genomes of length {self.spec.genome_length}, got {g.shape}")
        self._put("genome", g)
        self.use_ann = True

    def set_sensor_noise(self, noise) -> None:
        """(n_worlds, N_IN) added to the network's inputs from the next control period on (the
        sensors themselves, which fitness and outcomes read, stay exact); zeros for none."""
        self._put("noise", np.asarray(noise, float))

    def set_raw_outputs(self, raw) -> None:
        """Bypass the ANN: fixed raw outputs (n_worlds, N_OUT) in (-1, 1) (for tests and scripted checks)."""
        self._put("raw", np.asarray(raw, float))
        self.use_ann = False

    def set_lights(self, rows) -> None:
        """Light rows (dog.light), (LIGHT_N,) for all worlds or (n_worlds, LIGHT_N)."""
        self._put("light_f", np.asarray(rows, float))

    def reset(self, posture="stand", yaw_deg=0.0, height=None) -> None:
        """All worlds to a posture (one name, or one per world) turned by ``yaw_deg`` about z (one
        value or one per world), the root optionally at ``height`` (m), the CPG on its limit cycle at
        the gait's phases, time 0."""
        self.sim.reset()
        names = [posture] * self.n_worlds if isinstance(posture, str) else list(posture)
        if len(names) != self.n_worlds:
            raise ValueError(f"reset: {len(names)} postures for {self.n_worlds} worlds")
        keys = {n: self.model.keyframe(n) for n in set(names)}
        q = np.array([keys[n]["qpos"] for n in names], float)
        yaw = np.deg2rad(np.broadcast_to(np.asarray(yaw_deg, float), (self.n_worlds,)))
        for w in range(self.n_worlds):
            q[w, 3:7] = quat_mul([np.cos(yaw[w] / 2), 0.0, 0.0, np.sin(yaw[w] / 2)], q[w, 3:7])
        if height is not None:
            q[:, 2] = height
        self.sim.set_qpos(q)
        self.sim.set_ctrl(np.array([keys[n]["ctrl"] for n in names], float))
        th = -2 * np.pi * np.asarray(GAIT_PHASES[self.cpg_params.gait])
        r = 0.1  # a small start on the limit cycle: the legs begin near their standing pose
        self._put("cpg", np.concatenate([r * np.cos(th), r * np.sin(th)]))
        self.time = 0.0

    def device_arrays(self) -> dict:
        """The controller's arrays as Taichi ndarrays, for kernels of other packages that run
        between control periods (fitness, composition): genome (W, G), sens (W, N_IN), raw (W, N_OUT:
        the network's last outputs), lightpos (W, 3), light_f (W, LIGHT_N), dmap (DM_N,)."""
        return {k: self._a[k] for k in ("genome", "sens", "raw", "lightpos", "light_f", "dmap")}

    @property
    def np_dtype(self):
        """The numpy dtype of the device's reals (float32 or float64)."""
        return self._np

    def sense(self) -> None:
        """Read the sensors now (kernel_control does so at the start of every control period)."""
        a, d = self._a, self.sim.device_arrays()
        kernel_sense(self.time, a["dmap"], a["sens"], a["cpg"], a["light_f"], a["lightpos"], d["qpos"], d["xpos"],
                     d["xmat"], d["subvol"], d["con_i"], d["ncon"])

    def control_step(self, after_control=None) -> None:
        """One control period: the control kernel, ``after_control(self)`` if given (it may change the
        servo targets, e.g. to blend controllers), then physics_per_control physics steps."""
        if self._control_launch is None:
            a, d = self._a, self.sim.device_arrays()
            self._control_launch = BoundKernel(kernel_control, (
                self.time, self.control_dt, self.cpg_params.substeps, int(self.use_ann),
                tiphys.runtime.backend.world_spread(self.n_worlds), a["dmap"], a["layers"], a["io"],
                a["cpg_f"], a["genome"], a["act"], a["raw"], a["sens"], a["noise"], a["cpg"], a["light_f"],
                a["lightpos"],
                d["qpos"], d["xpos"], d["xmat"], d["subvol"], d["con_i"], d["ncon"], d["ctrl"]))
        self._control_launch(self.time, self.control_dt, self.cpg_params.substeps, int(self.use_ann))
        if after_control is not None:
            after_control(self)
        self.sim.step(self.physics_per_control)
        self.time += self.physics_per_control * self.model.timestep

    def run(self, n_control: int) -> None:
        for _ in range(int(n_control)):
            self.control_step()

    # readouts (numpy, for tests, recordings and fitness on the host)
    def sensors(self) -> np.ndarray:
        return self._read("sens")

    def raw_outputs(self) -> np.ndarray:
        return self._read("raw")

    def cpg_state(self) -> np.ndarray:
        return self._read("cpg")

    def light_positions(self) -> np.ndarray:
        return self._read("lightpos")
