"""The Simulator's read-outs: derived per-world quantities as numpy arrays, world axis first."""

from __future__ import annotations

import numpy as np
import taichi as ti

from . import layout as L
from .kernels.rays import kernel_ranges
from .pipeline import kernel_wet
from .runtime import hostmem


class Readouts:
    """Simulator's read-outs (mixed into tiphys.Simulator)."""

    def submerged_fraction(self) -> np.ndarray:
        """(n_worlds, nbody): fraction of each body's volume under water at the last step (0 for the
        world body and for bodies without geometry)."""
        v = self._get("subvol")
        with np.errstate(divide="ignore", invalid="ignore"):
            f = np.where(self.body_volume > 0, v / self.body_volume, 0.0)
        return np.clip(f, 0.0, 1.0)

    def wet_triangles(self) -> np.ndarray:
        """(n_worlds, n_triangles) bool: surface triangles at least partly under water in the current
        poses (classified as the fluid stage does; computed on request, not in every step)."""
        if self.water is None:
            return np.zeros((self.n_worlds, 0), bool)
        m, s = self._m, self._s
        hostmem.check(s["wet"])
        kernel_wet(m["body_i"], s["xpos"], s["xmat"], m["tri"], m["body_tri"], s["fluid_f"], s["wet"])
        return hostmem.to_numpy(s["wet"])[:, self._tri_index].astype(bool)

    def waterline_triangles(self) -> np.ndarray:
        """(n_worlds,): surface triangles the waterline cut at the last step (clipped exactly; a
        finer ``Water.resolution`` makes more of them)."""
        return hostmem.to_numpy(self._s["ncut"])

    def fluid_force(self) -> np.ndarray:
        """(n_worlds, nbody, 6): fluid force and torque (about the centre of mass) of the last step."""
        return self._get("xfrc_fluid")


    # ---- derived quantities -------------------------------------------------------------
    def body_pos(self) -> np.ndarray:
        """Body frame origins, (n_worlds, nbody, 3), world frame (body 0 is the world)."""
        return self._get("xpos")

    def body_quat(self) -> np.ndarray:
        """Body orientations, (n_worlds, nbody, 4) wxyz."""
        return self._get("xquat")

    def body_xmat(self) -> np.ndarray:
        """Body rotation matrices, (n_worlds, nbody, 3, 3)."""
        return self._get("xmat")

    def body_com(self) -> np.ndarray:
        """Body centres of mass, (n_worlds, nbody, 3)."""
        return self._get("xipos")

    def body_velocity(self) -> np.ndarray:
        """Body velocities, (n_worlds, nbody, 6): world angular velocity, then the world linear
        velocity of the body's centre of mass."""
        cv = self._get("cvel")
        w, v0 = cv[..., :3], cv[..., 3:]
        return np.concatenate([w, v0 + np.cross(w, self.body_com())], axis=-1)

    def actuator_force(self) -> np.ndarray:
        """Actuator forces of the last step (after clipping), (n_worlds, nu)."""
        return self._get("act_force")[:, : self.model.nu]

    def ranges(self) -> np.ndarray:
        """(n_worlds, nray): every range sensor's distance (m) to the first geom it hits in the
        current poses, its cutoff where none is nearer (ModelBuilder.add_rangefinder; computed on
        request, not in every step)."""
        m, s = self._m, self._s
        hostmem.check(s["ranges"])
        kernel_ranges(m["ray_i"], m["ray_f"], m["geom_i"], m["geom_f"], s["xpos"], s["xmat"], s["ranges"])
        return hostmem.to_numpy(s["ranges"])[:, : len(self.model.ray_body)]

    def ncon(self) -> np.ndarray:
        """Active contacts of the last step, (n_worlds,)."""
        return hostmem.to_numpy(self._s["ncon"])

    def solver_iterations(self) -> np.ndarray:
        """Projected Gauss-Seidel sweeps the last step took, (n_worlds,): ``iterations`` unless the
        sweeps met ``tolerance`` earlier (1 where a world had no constraint rows: a sweep over
        nothing changes nothing)."""
        return hostmem.to_numpy(self._s["niter"])

    def contacts(self, world: int = 0) -> list:
        """Active contacts of the last step in one world: dicts with point, normal, separation,
        bodies, geoms and the normal impulse (N s)."""
        world = int(world)
        n = int(self.ncon()[world])
        cf, ci, rf = (self._one_world(k, world) for k in ("con_f", "con_i", "row_f"))
        cf, ci = cf[:n], ci[:n]
        return [dict(point=cf[c, 0:3], normal=cf[c, 3:6], separation=float(cf[c, 6]),
                     body1=int(ci[c, 1]), body2=int(ci[c, 2]), geom1=int(ci[c, 3]), geom2=int(ci[c, 4]),
                     normal_impulse=float(rf[3 * c, L.RF_LAMBDA])) for c in range(n)]

    def _one_world(self, name, world) -> np.ndarray:
        """A copy of one world's rows of a state array (without copying the other worlds' first)."""
        v = hostmem.view(self._s[name])
        return (hostmem.to_numpy(self._s[name]) if v is None else v)[world].copy()

    def memory_per_world(self) -> int:
        """Bytes of device memory one world's state takes (every (n_worlds, ...) array; the model's
        arrays, shared by all worlds, are not counted)."""
        total = 0
        for a in self._s.values():
            itemsize = 8 if a.dtype in (ti.f64, ti.i64) else 4
            total += int(np.prod(a.shape)) * int(np.prod(a.element_shape or (1,))) * itemsize
        return total // self.n_worlds

