"""The Simulator's per-world physics: gravity, friction, masses, limits, servos and the fluid, each one
value for all worlds or one per world (for ablations and drawn starts in one batch)."""

from __future__ import annotations

import numpy as np

from . import layout as L
from .runtime import hostmem
from .water import (
    FL_AIR_RHO,
    FL_BUOY,
    FL_CD,
    FL_CF,
    FL_CURRENT,
    FL_LEVEL,
    FL_LIN,
    FL_N,
    FL_RHO,
)


class PhysicsParams:
    """Simulator's per-world physics setters (mixed into tiphys.Simulator)."""

    def set_world_params(self, gravity=None, friction=None, mass_scale=None, damping_scale=None,
                         limits=None, self_collision=None, actuator_kp=None, actuator_kv=None,
                         actuator_force_scale=None) -> None:
        """Per-world physics. Each argument is a scalar (or a 3-vector for gravity) for all worlds,
        or one value per world; ``actuator_*`` also take (nu,) or (n_worlds, nu). Called with no
        argument it restores the model's own physics. ``friction`` and ``mass_scale`` scale the
        model's values; ``self_collision`` switches it (1/0); ``limits`` is 0 (no joint limits), 1 (the
        model's) or a factor on every range's half-width about its centre (2: twice as wide)."""
        W, m = self.n_worlds, self.model
        if not hasattr(self, "_wf"):
            self._wf = np.zeros((W, L.WP_N))
            self._aw = np.zeros((W, max(m.nu, 1), L.AW_N))
        fresh = all(v is None for v in (gravity, friction, mass_scale, damping_scale, limits,
                                        self_collision, actuator_kp, actuator_kv, actuator_force_scale))
        if fresh:
            self._wf[:] = 0
            self._wf[:, L.WP_GRAVITY:L.WP_GRAVITY + 3] = m.gravity
            self._wf[:, [L.WP_FRICTION, L.WP_MASS, L.WP_DAMPING, L.WP_LIMITS, L.WP_SELFCOLL]] = 1.0
            self._aw[:, : m.nu, L.AW_KP] = m.act_kp
            self._aw[:, : m.nu, L.AW_KV] = m.act_kv
            self._aw[:, :, L.AW_FSCALE] = 1.0
        if gravity is not None:
            self._wf[:, L.WP_GRAVITY:L.WP_GRAVITY + 3] = self._rows("gravity", gravity, 3)
        for val, col, what in ((friction, L.WP_FRICTION, "friction"), (mass_scale, L.WP_MASS, "mass_scale"),
                               (damping_scale, L.WP_DAMPING, "damping_scale"), (limits, L.WP_LIMITS, "limits"),
                               (self_collision, L.WP_SELFCOLL, "self_collision")):
            if val is not None:
                v = np.broadcast_to(np.asarray(val, float).reshape(-1), (W,)) if np.size(val) in (1, W) else None
                if v is None or not np.all(np.isfinite(v)) or np.any(v < 0):
                    raise ValueError(f"set_world_params: {what} needs one non-negative value or {W}")
                self._wf[:, col] = v
        for val, col, what in ((actuator_kp, L.AW_KP, "actuator_kp"), (actuator_kv, L.AW_KV, "actuator_kv"),
                               (actuator_force_scale, L.AW_FSCALE, "actuator_force_scale")):
            if val is not None:
                v = np.asarray(val, float)
                v = np.broadcast_to(v.reshape(-1, 1) if v.ndim == 1 and v.size == W and W != m.nu else v, (W, m.nu))
                if not np.all(np.isfinite(v)) or np.any(v < 0):
                    raise ValueError(f"set_world_params: {what} must be finite and non-negative")
                self._aw[:, : m.nu, col] = v
        self._put("world_f", self._wf)
        self._put("act_w", self._aw)
        hostmem.fill(self._s["momvalid"], 0)

    # ---- water --------------------------------------------------------------------------
    def set_fluid_params(self, level=None, density=None, buoyancy=None, pressure_drag=None, skin_friction=None,
                         linear_drag=None, air_drag=None, current=None) -> None:
        """Per-world fluid, for ablations in one batch. ``level`` (m) and ``density`` (kg/m^3) are
        values; ``buoyancy``, ``pressure_drag``, ``skin_friction``, ``linear_drag`` and ``air_drag``
        scale the ``Water``'s own (0 switches an effect off); ``current`` is (3,) or (n_worlds, 3)
        m/s. Each takes one value for all worlds or one per world; no argument restores the
        ``Water``'s settings."""
        if self.water is None:
            raise ValueError("set_fluid_params: this simulator has no water (pass water=tiphys.Water())")
        W = self.n_worlds
        if not hasattr(self, "_ff") or all(v is None for v in (level, density, buoyancy, pressure_drag,
                                                                skin_friction, linear_drag, air_drag, current)):
            self._ff = np.broadcast_to(self.water.world_row(), (W, FL_N)).copy()
        base = self.water.world_row()

        def per_world(v, what):
            a = np.asarray(v, float).reshape(-1)
            if a.size not in (1, W) or not np.all(np.isfinite(a)):
                raise ValueError(f"set_fluid_params: {what} needs one finite value or {W}")
            return np.broadcast_to(a, (W,))

        if level is not None:
            self._ff[:, FL_LEVEL] = per_world(level, "level")
        if density is not None:
            self._ff[:, FL_RHO] = per_world(density, "density")
        for val, cols, what in ((buoyancy, [FL_BUOY], "buoyancy"), (pressure_drag, [FL_CD], "pressure_drag"),
                                (skin_friction, [FL_CF], "skin_friction"), (linear_drag, [FL_LIN], "linear_drag"),
                                (air_drag, [FL_AIR_RHO], "air_drag")):
            if val is not None:
                v = per_world(val, what)
                if np.any(v < 0):
                    raise ValueError(f"set_fluid_params: {what} must be non-negative")
                for c in cols:
                    self._ff[:, c] = base[c] * v
        if current is not None:
            self._ff[:, FL_CURRENT:FL_CURRENT + 3] = self._rows("current", current, 3)
        self._put("fluid_f", self._ff)

