"""The immutable model: flat arrays that describe bodies, joints, geoms and actuators.

Built by ``ModelBuilder.finalize()`` (or ``load_mjcf``). Layout and indexing follow MuJoCo's
mjModel: body 0 is the world, bodies are in topological order (parent before child), joints
are ordered by body, and ``qpos``/``qvel`` addresses (``jnt_qposadr``, ``jnt_dofadr``) are
MuJoCo's. Everything that changes during a simulation lives in the ``Simulator``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import layout as L


@dataclass(frozen=True)
class Model:
    """Shapes use nbody, njnt, nq, nv, ngeom, nu, npair, nslot (contact candidate points)."""

    timestep: float
    gravity: np.ndarray  # (3,)
    # bodies
    body_names: tuple
    body_parent: np.ndarray  # (nbody,) int
    body_pos: np.ndarray  # (nbody, 3) offset in the parent frame
    body_quat: np.ndarray  # (nbody, 4) wxyz, orientation in the parent frame
    body_mass: np.ndarray  # (nbody,)
    body_ipos: np.ndarray  # (nbody, 3) centre of mass in the body frame
    body_inertia: np.ndarray  # (nbody, 3, 3) about the centre of mass, body frame
    body_jntadr: np.ndarray
    body_jntnum: np.ndarray
    body_dofadr: np.ndarray
    body_dofnum: np.ndarray
    body_lastdof: np.ndarray  # (nbody,) last dof of the body or of its nearest ancestor, -1 if none
    # joints
    jnt_names: tuple
    jnt_type: np.ndarray
    jnt_body: np.ndarray
    jnt_qposadr: np.ndarray
    jnt_dofadr: np.ndarray
    jnt_pos: np.ndarray  # (njnt, 3) anchor in the body frame
    jnt_axis: np.ndarray  # (njnt, 3) unit axis in the body frame
    jnt_limited: np.ndarray
    jnt_range: np.ndarray  # (njnt, 2) radians (hinge) or metres (slide)
    # dofs
    dof_body: np.ndarray
    dof_jnt: np.ndarray
    dof_parent: np.ndarray  # (nv,) previous dof on the path to the root, -1 at the root
    dof_damping: np.ndarray
    dof_armature: np.ndarray
    # geoms
    geom_names: tuple
    geom_type: np.ndarray
    geom_body: np.ndarray
    geom_pos: np.ndarray
    geom_quat: np.ndarray
    geom_size: np.ndarray  # (ngeom, 3)
    geom_friction: np.ndarray  # (ngeom,) sliding friction coefficient
    geom_contype: np.ndarray
    geom_conaffinity: np.ndarray
    geom_rbound: np.ndarray
    geom_hulladr: np.ndarray
    geom_hullnum: np.ndarray
    geom_rgba: np.ndarray  # (ngeom, 4)
    geom_volume: np.ndarray  # (ngeom,) enclosed volume (0 for planes)
    hull_vert: np.ndarray  # (nhull, 3) convex-hull vertices of mesh geoms, geom frame
    geom_mesh: tuple  # per geom: a trimesh.Trimesh for mesh geoms, else None
    # contact pairs
    pair_kind: np.ndarray
    pair_geom1: np.ndarray
    pair_geom2: np.ndarray
    pair_slotadr: np.ndarray
    pair_slotnum: np.ndarray
    pair_self: np.ndarray  # (npair,) 1 between two moving bodies: switched by the worlds' self_collision
    # actuators
    act_names: tuple
    act_type: np.ndarray
    act_jnt: np.ndarray
    act_gear: np.ndarray
    act_kp: np.ndarray
    act_kv: np.ndarray
    act_ctrllimited: np.ndarray
    act_ctrlrange: np.ndarray
    act_forcelimited: np.ndarray
    act_forcerange: np.ndarray
    act_body: np.ndarray  # (nu,) the body a thrust pushes (-1 for joint actuators)
    act_site: np.ndarray  # (nu, 3) where a thrust acts, body frame
    act_axis: np.ndarray  # (nu, 3) a thrust's unit direction, body frame
    act_torque: np.ndarray  # (nu,) a thrust's reaction-torque ratio (m): torque = -ratio * thrust about the axis
    # range sensors (tiphys.kernels.rays)
    ray_names: tuple
    ray_body: np.ndarray  # (nray,) the body carrying each (0: fixed in the world)
    ray_pos: np.ndarray  # (nray, 3) origin, body frame
    ray_axis: np.ndarray  # (nray, 3) unit direction, body frame
    ray_cutoff: np.ndarray  # (nray,) the longest distance measured (reported when nothing is nearer)
    # defaults and postures
    qpos0: np.ndarray  # (nq,)
    keyframes: dict = field(default_factory=dict)  # name -> {"qpos", "qvel", "ctrl"}
    source: str = "<builder>"

    @property
    def nbody(self) -> int:
        return len(self.body_parent)

    @property
    def njnt(self) -> int:
        return len(self.jnt_type)

    @property
    def nq(self) -> int:
        return len(self.qpos0)

    @property
    def nv(self) -> int:
        return len(self.dof_body)

    @property
    def ngeom(self) -> int:
        return len(self.geom_type)

    @property
    def nu(self) -> int:
        return len(self.act_type)

    @property
    def npair(self) -> int:
        return len(self.pair_kind)

    @property
    def nslot(self) -> int:
        return int(self.pair_slotnum.sum()) if len(self.pair_slotnum) else 0

    @property
    def total_mass(self) -> float:
        return float(self.body_mass.sum())

    def body(self, name: str) -> int:
        """Index of the body called ``name``."""
        return _index(self.body_names, name, "body")

    def joint(self, name: str) -> int:
        return _index(self.jnt_names, name, "joint")

    def actuator(self, name: str) -> int:
        return _index(self.act_names, name, "actuator")

    def geom(self, name: str) -> int:
        return _index(self.geom_names, name, "geom")

    def keyframe(self, name: str) -> dict:
        if name not in self.keyframes:
            raise KeyError(f"no keyframe {name!r}; the model has {sorted(self.keyframes)}")
        return self.keyframes[name]


def _index(names, name, what) -> int:
    try:
        return names.index(name)
    except ValueError:
        raise KeyError(f"no {what} named {name!r}") from None


def pack_model(m) -> dict:
    """A tiphys.model.Model's arrays in the packed column layouts above (numpy, float64 / int32),
    as the simulator uploads them."""
    nb = m.nbody
    body_i = np.stack([m.body_parent, m.body_jntadr, m.body_jntnum, m.body_dofadr, m.body_dofnum,
                       m.body_lastdof], axis=1)
    body_f = np.concatenate([m.body_pos, m.body_quat, m.body_ipos, m.body_inertia.reshape(nb, 9),
                             m.body_mass[:, None]], axis=1)
    jnt_i = np.stack([m.jnt_type, m.jnt_body, m.jnt_qposadr, m.jnt_dofadr, m.jnt_limited], axis=1)
    jnt_f = np.concatenate([m.jnt_pos, m.jnt_axis, m.jnt_range], axis=1)
    dof_q = np.full(m.nv, -1)
    for j in range(m.njnt):
        if m.jnt_type[j] in (L.JNT_HINGE, L.JNT_SLIDE):
            dof_q[m.jnt_dofadr[j]] = m.jnt_qposadr[j]
    # every dof's ancestors as a flat list: the tree walks of the solves then load indices that do
    # not depend on one another, instead of chasing parent links (a chain of dependent loads)
    anc = []
    for d in range(m.nv):
        a, p = [], int(m.dof_parent[d])
        while p >= 0:
            a.append(p)
            p = int(m.dof_parent[p])
        anc.append(a)
    depth = max([len(a) for a in anc] + [1])
    dof_anc = np.array([a + [-1] * (depth - len(a)) for a in anc], dtype=int).reshape(m.nv, depth)
    # and its descendants (the rows that update its own in the factorization), in increasing order
    desc = [[] for _ in range(m.nv)]
    for k in range(m.nv):
        for a in anc[k]:
            desc[a].append(k)
    ndesc = max([len(a) for a in desc] + [1])
    dof_desc = np.array([a + [-1] * (ndesc - len(a)) for a in desc], dtype=int).reshape(m.nv, ndesc)
    dof_i = np.concatenate([np.stack([m.dof_body, m.dof_jnt, m.dof_parent, dof_q, [len(a) for a in anc],
                                      [len(a) for a in desc], np.full(m.nv, L.DI_ANC + depth)], axis=1)
                            .reshape(m.nv, L.DI_ANC), dof_anc, dof_desc], axis=1)
    dof_f = np.stack([m.dof_damping, m.dof_armature], axis=1)
    geom_i = np.stack([m.geom_type, m.geom_body, m.geom_contype, m.geom_conaffinity, m.geom_hulladr,
                       m.geom_hullnum], axis=1)
    geom_f = np.concatenate([m.geom_pos, m.geom_quat, m.geom_size, m.geom_friction[:, None],
                             m.geom_rbound[:, None]], axis=1)
    pair_i = np.stack([m.pair_kind, m.pair_geom1, m.pair_geom2, m.pair_slotadr, m.pair_slotnum, m.pair_self], axis=1) \
        if m.npair else np.zeros((1, L.PI_N))
    if m.nu:
        act_dof = np.where(m.act_jnt >= 0, m.jnt_dofadr[np.maximum(m.act_jnt, 0)], -1)
        act_i = np.stack([m.act_type, act_dof, m.act_ctrllimited, m.act_forcelimited, m.act_body], axis=1)
        act_f = np.concatenate([m.act_gear[:, None], m.act_ctrlrange, m.act_forcerange, m.act_site, m.act_axis,
                                m.act_torque[:, None]], axis=1)
    else:
        act_i = np.array([[0, -1, 0, 0, -1]])
        act_f = np.zeros((1, L.AF_N))
    hull = m.hull_vert if len(m.hull_vert) else np.zeros((1, 3))
    nray = len(m.ray_body)
    ray_i = m.ray_body[:, None] if nray else np.zeros((1, L.RAYI_N))
    ray_f = np.concatenate([m.ray_pos, m.ray_axis, m.ray_cutoff[:, None]], axis=1) if nray else np.zeros((1, L.RAYF_N))
    return dict(body_i=body_i, body_f=body_f, jnt_i=jnt_i, jnt_f=jnt_f, dof_i=dof_i, dof_f=dof_f,
                geom_i=geom_i, geom_f=geom_f, hull=hull, pair_i=pair_i, act_i=act_i, act_f=act_f, ray_i=ray_i,
                ray_f=ray_f)
