"""Simulator: the state of ``n_worlds`` independent copies of one model, stepped in parallel.

The numpy-facing methods follow MuJoCo's conventions (``qpos`` with wxyz quaternions, free-joint
``qvel`` as world linear velocity then body-frame angular velocity), so that tiphys and MuJoCo
states can be compared directly. Every array has the world axis first.
"""

from __future__ import annotations

import numpy as np
import taichi as ti

from . import layout as L
from . import stages
from .config import SolverOptions
from .model import Model, pack_model
from .pipeline import kernel_step
from .runtime import backend, hostmem
from .runtime.launch import BoundKernel
from .sim_params import PhysicsParams
from .sim_readouts import Readouts
from .water import (
    FL_N,
    TRI_N,
    Water,
    chunk_bodies,
    fluid_rows,
    surface_triangles,
    triangle_rows,
)


def _size_class(n: int) -> int:
    """The size of a thread-local array for n entries: a power of two from 32 (a template of the
    step, so one compilation per class, not per model)."""
    size = 32
    while size < n:
        size *= 2
    return size


class Simulator(PhysicsParams, Readouts):
    """``n_worlds`` copies of ``model``; allocate once, then step, reset and refill.

    Options: ``timestep`` (default: the model's), ``solver`` (a ``SolverOptions``) or its fields
    as keyword arguments (``iterations=40``). ``stages``: step with one kernel per stage
    (tiphys/stages.py: the same arithmetic) instead of one fused kernel; default (None) on Vulkan
    only, whose devices may bind too few arrays to one kernel for the fused one.
    """

    def __init__(self, model: Model, n_worlds: int = 1, timestep: float | None = None,
                 solver: SolverOptions | None = None, water: Water | None = None, stages: bool | None = None,
                 **solver_kw):
        backend.ensure_init()
        if not isinstance(model, Model):
            raise TypeError("Simulator needs a tiphys.Model (from ModelBuilder.finalize or load_mjcf)")
        if int(n_worlds) < 1:
            raise ValueError(f"n_worlds must be at least 1, got {n_worlds}")
        if model.nv == 0:
            raise ValueError(f"{model.source}: the model has no degrees of freedom; nothing to simulate")
        self.model = model
        self.n_worlds = W = int(n_worlds)
        self.timestep = float(timestep if timestep is not None else model.timestep)
        if not self.timestep > 0:
            raise ValueError(f"timestep must be positive, got {timestep}")
        self.options = (solver or SolverOptions()).with_(**solver_kw)
        self.real = real = backend.real_dtype()
        self._np_real = np.float32 if real == ti.f32 else np.float64
        nb, nq, nv, nu = model.nbody, model.nq, model.nv, max(model.nu, 1)
        nslot = max(model.nslot, 1)
        cap = self.options.max_contacts
        self.max_contacts = C = max(1, min(model.nslot, 64) if cap is None else int(cap))
        nlim = max(int(model.jnt_limited.sum()), 1)
        # thread-local arrays in the step hold maxv >= nv entries: a power of two from 32, so the
        # step compiles once for every model of up to 32 dofs (a few more times for larger ones).
        # The constraint rows J and Y are padded with zeros to maxv columns, so that their loops run
        # a full vector body (with nv = 28 a loop vectorised 32 at a time never ran it; func_pgs)
        self._maxv = maxv = _size_class(max(nv, nb))
        # the broad phase's thread-local bounding spheres: likewise
        self._maxg = _size_class(model.ngeom)
        R = 3 * C + nlim
        vec3 = ti.types.vector(3, real)
        vec4 = ti.types.vector(4, real)
        vec6 = ti.types.vector(6, real)
        mat3 = ti.types.matrix(3, 3, real)
        vec13 = ti.types.vector(13, real)

        def nd(shape, dtype=real):
            return hostmem.new(dtype, shape)

        self._m = {}
        for k, v in pack_model(model).items():
            dt = ti.i32 if k.endswith("_i") else real
            a = nd(v.shape, dt)
            hostmem.from_numpy(a, np.ascontiguousarray(v, dtype=np.int32 if dt == ti.i32 else self._np_real))
            self._m[k] = a
        s = self._s = {}
        s["world_f"] = nd((W, L.WP_N))
        s["act_w"] = nd((W, nu, L.AW_N))
        for k, shape in (("qpos", (W, nq)), ("qvel", (W, nv)), ("ctrl", (W, nu)),
                         ("qfrc_applied", (W, nv)), ("xfrc", (W, nb, 6)), ("qfrc", (W, nv)),
                         ("vnew", (W, 1, nv)), ("vaux", (W, 1, nv)), ("act_force", (W, nu)),
                         ("M", (W * nv * nv,)),  # flat: kernels/tree_solve.func_mi
                         ("mom", (W, nv)), ("rhs", (W, nv)), ("adiag", (W, nv)),
                         ("con_f", (W, C, L.CF_N)), ("J", (W, R, maxv)),
                         ("Y", (W, R, maxv)), ("row_f", (W, R, L.RF_N)), ("slot_lam", (W, nslot, 3))):
            s[k] = nd(shape)
        s["ranges"] = nd((W, max(len(model.ray_body), 1)))
        s["failed"] = nd((W,), ti.i32)
        s["momvalid"] = nd((W,), ti.i32)
        s["ncon"] = nd((W,), ti.i32)
        s["niter"] = nd((W,), ti.i32)
        s["con_i"] = nd((W, C, L.CI_N), ti.i32)
        s["warm_slot"] = nd((W, C), ti.i32)  # the slots of the last step's contacts (warm starts)
        s["lim_dof"] = nd((W, nlim), ti.i32)
        for k, dt in (("xpos", vec3), ("xquat", vec4), ("xmat", mat3), ("xipos", vec3), ("cvel", vec6),
                      ("cfrc", vec6), ("binert", vec13), ("crb", vec13)):
            s[k] = nd((W, nb), dt)
        s["gxpos"] = nd((W, max(model.ngeom, 1)), vec3)
        s["gxmat"] = nd((W, max(model.ngeom, 1)), mat3)
        s["cdof"] = nd((W, nv), vec6)
        o = self.options
        self._opt_f = nd((9,))
        hostmem.from_numpy(self._opt_f, np.array([self.timestep, o.margin, o.angle_margin, o.erp, o.slop, o.warmstart,
                                         o.max_speed, o.max_push, o.tolerance], dtype=self._np_real))
        self._opt_i = nd((3,), ti.i32)
        hostmem.from_numpy(self._opt_i, np.array([o.iterations, o.sweeps, 0 if water is None else 1], dtype=np.int32))
        self._init_water(water, nd)
        # see pipeline.kernel_step: on the CPU, spread the world loop over >= 4096 iterations
        self._spread = backend.world_spread(W)
        # and step worlds in pairs through the symplectic sweeps (pipeline.kernel_step); a GPU's
        # thread does one world
        self._lanes = 2 if backend.current_arch() == "cpu" else 1
        self.stages = bool(backend.current_arch() == "vulkan" if stages is None else stages)
        if self.stages:
            s["stage_i"] = nd((W, 2), ti.i32)  # a world's contact and row counts, from stage to stage
        self._time = 0.0
        self._step_launch = None
        self.set_world_params()
        self.reset()

    def _init_water(self, water, nd) -> None:
        """Surface triangles and per-world fluid parameters (one dummy triangle without water)."""
        W, m = self.n_worlds, self.model
        if water is not None and not isinstance(water, Water):
            raise TypeError("water must be a tiphys.Water")
        self.water = water
        if water is None:
            tri, body_tri, vol = np.zeros((1, TRI_N)), np.zeros((m.nbody, 2), int), np.zeros(m.nbody)
            self._tri_index = np.zeros(0, int)
        else:
            verts, _, body_tri, vol = surface_triangles(m, water.resolution)
            verts, body_tri, self._tri_index = chunk_bodies(verts, body_tri)  # whole chunks per body
            tri = triangle_rows(verts)
        fl = fluid_rows(tri, body_tri)  # zeros without water: no body has a triangle
        self.body_volume = vol
        self.n_triangles = len(self._tri_index)  # the surface's, without the padding
        # stored column by column (TRI_N, ntri): the fluid stage's first pass over a body's
        # triangles then reads contiguous values and vectorises
        self._m["tri"] = nd(tri.T.shape)
        hostmem.from_numpy(self._m["tri"], np.ascontiguousarray(tri.T, dtype=self._np_real))
        self._m["body_tri"] = nd(body_tri.shape, ti.i32)
        hostmem.from_numpy(self._m["body_tri"], body_tri.astype(np.int32))
        self._m["fl"] = nd(fl.shape)
        hostmem.from_numpy(self._m["fl"], fl.astype(self._np_real))
        s = self._s
        s["fluid_f"] = nd((W, FL_N))
        s["xfrc_fluid"] = nd((W, m.nbody, 6))
        s["subvol"] = nd((W, m.nbody))
        s["wet"] = nd((W, max(len(tri), 1)), ti.i32)
        s["ncut"] = nd((W,), ti.i32)
        if water is not None:
            self.set_fluid_params()

    # ---- internal -----------------------------------------------------------------------
    def _get(self, name) -> np.ndarray:
        return hostmem.to_numpy(self._s[name]).astype(np.float64 if name not in ("failed", "ncon") else np.int32)

    def _put(self, name, value: np.ndarray) -> None:
        hostmem.from_numpy(self._s[name], value)

    def _rows(self, what: str, a, n: int, worlds=None) -> np.ndarray:
        """Broadcast one row or one row per world to (n_worlds, n); reject bad shapes and NaN."""
        a = np.asarray(a, dtype=np.float64)
        count = self.n_worlds if worlds is None else len(worlds)
        if a.ndim == 1:
            a = a[None, :]
        if a.ndim != 2 or a.shape[1] != n or a.shape[0] not in (1, count):
            raise ValueError(f"{what}: expected shape ({n},) or ({count}, {n}), got {np.shape(a)}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{what}: contains NaN or inf")
        return np.broadcast_to(a, (count, n))

    def _world_index(self, worlds):
        if worlds is None:
            return None
        idx = np.atleast_1d(np.asarray(worlds, dtype=int))
        if idx.size and (idx.min() < 0 or idx.max() >= self.n_worlds):
            raise IndexError(f"worlds {idx.tolist()} out of range 0..{self.n_worlds - 1}")
        return idx

    def _set_rows(self, name, what, a, n, worlds=None):
        idx = self._world_index(worlds)
        rows = self._rows(what, a, n, idx)
        if idx is None:
            full = np.array(rows)
        else:
            full = self._get(name)
            full[idx] = rows
        if name == "qpos":
            full = self._normalize_quats(full)
        self._put(name, full)
        if name in ("qpos", "qvel"):
            hostmem.fill(self._s["momvalid"], 0)

    def _normalize_quats(self, q: np.ndarray) -> np.ndarray:
        q = np.array(q)
        m = self.model
        for j in range(m.njnt):
            t = m.jnt_type[j]
            if t in (L.JNT_FREE, L.JNT_BALL):
                a = m.jnt_qposadr[j] + (3 if t == L.JNT_FREE else 0)
                n = np.linalg.norm(q[:, a:a + 4], axis=1, keepdims=True)
                if np.any(n < 1e-12):
                    raise ValueError(f"set_qpos: joint {m.jnt_names[j]!r} has a zero quaternion")
                q[:, a:a + 4] /= n
        return q

    # ---- state --------------------------------------------------------------------------
    def qpos(self) -> np.ndarray:
        """Joint positions, (n_worlds, nq), MuJoCo layout."""
        return self._get("qpos")[:, : self.model.nq]

    def qvel(self) -> np.ndarray:
        """Joint velocities, (n_worlds, nv), MuJoCo layout and frames."""
        return self._get("qvel")

    def ctrl(self) -> np.ndarray:
        """Actuator controls, (n_worlds, nu)."""
        return self._get("ctrl")[:, : self.model.nu]

    def set_qpos(self, a, worlds=None) -> None:
        """Set qpos from (nq,) (broadcast) or (n_worlds, nq) / (len(worlds), nq)."""
        self._set_rows("qpos", "set_qpos", a, self.model.nq, worlds)
        self.forward()

    def set_qvel(self, a, worlds=None) -> None:
        self._set_rows("qvel", "set_qvel", a, self.model.nv, worlds)
        self.forward()

    def set_ctrl(self, a, worlds=None) -> None:
        if self.model.nu == 0:
            raise ValueError("set_ctrl: the model has no actuators")
        self._set_rows("ctrl", "set_ctrl", a, self.model.nu, worlds)

    def set_qfrc_applied(self, a, worlds=None) -> None:
        """Generalized forces added every step, (n_worlds, nv)."""
        self._set_rows("qfrc_applied", "set_qfrc_applied", a, self.model.nv, worlds)

    def set_xfrc_applied(self, a) -> None:
        """World-frame force and torque at each body's centre of mass, (n_worlds, nbody, 6)."""
        a = np.asarray(a, float)
        shape = (self.n_worlds, self.model.nbody, 6)
        a = np.broadcast_to(a, shape) if a.shape in ((6,), (self.model.nbody, 6)) else a
        if a.shape != shape or not np.all(np.isfinite(a)):
            raise ValueError(f"set_xfrc_applied: expected finite values of shape {shape}, got {np.shape(a)}")
        self._put("xfrc", a)

    def set_keyframe(self, name: str, worlds=None) -> None:
        """Load a keyframe's qpos, qvel and ctrl."""
        k = self.model.keyframe(name)
        self.set_qpos(k["qpos"], worlds)
        self.set_qvel(k["qvel"], worlds)
        if self.model.nu:
            self.set_ctrl(k["ctrl"], worlds)

    def reset(self, worlds=None) -> None:
        """Back to the model's qpos0, zero velocity, control and applied forces; clears ``failed``
        (diverged and paused worlds)."""
        m = self.model
        idx = self._world_index(worlds)
        if idx is None:
            self._time = 0.0
            for k in ("qvel", "ctrl", "qfrc_applied", "xfrc", "slot_lam"):
                hostmem.fill(self._s[k], 0)
            hostmem.fill(self._s["failed"], 0)
            hostmem.fill(self._s["ncon"], 0)
            self._put("qpos", np.broadcast_to(m.qpos0, (self.n_worlds, m.nq)))
        else:
            for k in ("qvel", "ctrl", "qfrc_applied", "xfrc", "slot_lam", "failed"):
                a = self._get(k)
                a[idx] = 0
                self._put(k, a)
            q = self._get("qpos")
            q[idx] = m.qpos0
            self._put("qpos", q)
        hostmem.fill(self._s["momvalid"], 0)
        self.forward()

    @property
    def time(self) -> float:
        """Simulated time since the last full reset (s)."""
        return self._time

    def failed(self) -> np.ndarray:
        """(n_worlds,) bool: worlds that diverged and are frozen until reset."""
        return hostmem.to_numpy(self._s["failed"]) == L.WORLD_FAILED

    def paused(self) -> np.ndarray:
        """(n_worlds,) bool: worlds paused by ``pause`` (or by a kernel writing WORLD_PAUSED into
        ``failed``): not stepped, their state kept, until reset."""
        return hostmem.to_numpy(self._s["failed"]) == L.WORLD_PAUSED

    def pause(self, worlds) -> None:
        """Stop stepping ``worlds`` (a (n_worlds,) bool mask or indices) whose outcome is decided:
        each keeps its state and is skipped by every stage until reset; a diverged one stays failed."""
        st = hostmem.to_numpy(self._s["failed"])
        mask = np.zeros(self.n_worlds, bool)
        mask[np.asarray(worlds)] = True
        st = np.where(mask & (st == L.WORLD_LIVE), L.WORLD_PAUSED, st)
        hostmem.from_numpy(self._s["failed"], st.astype(np.int32))

    # ---- for kernels of other packages ----------------------------------------------------
    def device_arrays(self) -> dict:
        """The state as Taichi ndarrays, for kernels that run between steps on the same device (a
        controller reading sensors and writing ``ctrl``): qpos (W, nq), qvel (W, nv), ctrl (W, nu),
        xpos (W, nbody) vec3, xmat (W, nbody) mat3, subvol (W, nbody), con_i (W, C, 5), ncon (W,),
        failed (W,) (layout.WORLD_LIVE, WORLD_FAILED or WORLD_PAUSED). A kernel that writes qpos or
        qvel must call ``state_changed()`` afterwards."""
        return {k: self._s[k] for k in ("qpos", "qvel", "ctrl", "xpos", "xmat", "subvol", "con_i", "ncon",
                                        "failed")}

    def all_arrays(self) -> tuple:
        """(model arrays, state arrays): every ndarray the step kernel reads, by name, for tools that
        launch its stages on their own (benchmarks, tests); ``device_arrays`` is the stable subset."""
        return self._m, self._s

    def world_params(self) -> np.ndarray:
        """(n_worlds, WP_N): the per-world physics rows set_world_params last wrote (layout WP_*)."""
        return self._wf.copy()

    def state_changed(self) -> None:
        """Tell the simulator qpos/qvel were changed by an outside kernel (recomputes the momentum)."""
        hostmem.fill(self._s["momvalid"], 0)
        self.forward()

    # ---- stepping -----------------------------------------------------------------------
    def forward(self) -> None:
        """Recompute body poses and velocities from qpos and qvel.

        The step kernel with no step: its last stage is this kinematics, so a process loads one
        kernel from Taichi's cache, not two (each costs LLVM's work again at start-up)."""
        self._launch_step(0)

    def compile(self) -> None:
        """Compile (or load from Taichi's cache) the step kernel now, without changing the state.

        The stage kernels (``stages``) are compiled by one step, after which every state array is
        put back as it was."""
        if not self.stages:
            self.step(0)
            return
        kept = {k: hostmem.to_numpy(a) for k, a in self._s.items()}
        self._launch_step(1)
        for k, a in self._s.items():
            hostmem.from_numpy(a, kept[k])

    def step(self, n: int = 1) -> None:
        """Advance every world by ``n`` steps of ``timestep`` with the current controls."""
        n = int(n)
        if n < 0:
            raise ValueError(f"step: n must be non-negative, got {n}")
        self._launch_step(n)
        self._time += n * self.timestep

    def _launch_step(self, n: int) -> None:
        """kernel_step for n steps, then the kinematics of the final state."""
        if self.stages:
            self._launch_stages(n)
            return
        if self._step_launch is None:
            named = self._step_arrays(nsteps=n, spread=self._spread, lanes=self._lanes, water=self.water is not None,
                                      ncon_out=self._s["ncon"])
            self._step_launch = BoundKernel.by_name(kernel_step, named)
        # the arrays are allocated once, so the launch is bound to them once (tiphys.runtime.launch)
        self._step_launch(n)

    def _step_arrays(self, **extra) -> dict:
        """The step kernels' arguments by parameter name: the model's and the state's arrays, the
        options and the compile-time sizes, with ``extra``."""
        return dict(self._m, **self._s, opt_f=self._opt_f, opt_i=self._opt_i, maxv=self._maxv, maxg=self._maxg,
                    **extra)

    def _launch_stages(self, n: int) -> None:
        """The stage kernels of tiphys.stages, in order, n times, then the final kinematics."""
        if self._step_launch is None:
            named = self._step_arrays(nwc=stages.world_class(self.n_worlds), final=0)
            launches = [BoundKernel.by_name(kernel, named)
                        for kernel in stages.STEP if kernel is not stages.kernel_stage_fluid or self.water is not None]
            self._step_launch = (launches[0], launches[1:])
        kinematics, rest = self._step_launch
        for _ in range(n):
            kinematics(0)
            for launch in rest:
                launch()
        kinematics(1)
