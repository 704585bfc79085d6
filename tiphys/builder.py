"""ModelBuilder: collect bodies, joints, geoms and actuators in Python, then ``finalize()``.

Angles are radians here (the MJCF loader converts degrees). Example::

    b = ModelBuilder(timestep=0.002)
    b.add_ground(friction=1.0)
    box = b.add_body(pos=(0, 0, 0.5))
    b.add_free_joint(box)
    b.add_geom(box, "box", size=(0.1, 0.1, 0.1), density=500)
    model = b.finalize()
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import trimesh  # only meshes need it: importing it takes longer than the rest of tiphys

from . import geometry as geo
from .assembly import ModelError, contact_pairs, keyframe_state, mass_properties, subtree_mass
from .builder_acts import ActuatorsAndSensors
from .layout import (
    GEOM_MESH,
    GEOM_NAMES,
    GEOM_PLANE,
    JNT_BALL,
    JNT_FREE,
    JNT_HINGE,
    JNT_NQ,
    JNT_NV,
    JNT_SLIDE,
)
from .model import Model
from .rotations import quat_normalize

JOINT_TYPES = {"free": JNT_FREE, "ball": JNT_BALL, "slide": JNT_SLIDE, "hinge": JNT_HINGE}


@dataclass
class _Body:
    name: str
    parent: int
    pos: np.ndarray
    quat: np.ndarray
    mass: float | None = None
    com: np.ndarray | None = None
    inertia: np.ndarray | None = None


@dataclass
class _Joint:
    name: str
    body: int
    type: int
    pos: np.ndarray
    axis: np.ndarray
    limited: bool
    range: tuple
    damping: float
    armature: float
    order: int = 0


@dataclass
class _Geom:
    name: str
    body: int
    type: int
    size: np.ndarray
    pos: np.ndarray
    quat: np.ndarray
    mesh: trimesh.Trimesh | None
    density: float
    mass: float | None
    friction: float
    contype: int
    conaffinity: int
    rgba: np.ndarray
    props: geo.MassProps | None = None


@dataclass
class ModelBuilder(ActuatorsAndSensors):
    """Collects a model description; ``finalize()`` compiles it into an immutable ``Model``."""

    timestep: float = 0.002
    gravity: tuple = (0.0, 0.0, -9.81)
    source: str = "<builder>"
    _bodies: list = field(default_factory=list)
    _joints: list = field(default_factory=list)
    _geoms: list = field(default_factory=list)
    _acts: list = field(default_factory=list)
    _keys: dict = field(default_factory=dict)
    _rays: list = field(default_factory=list)  # (name, body, pos, unit axis, cutoff)
    _exclude: set = field(default_factory=set)

    def __post_init__(self):
        self._bodies.append(_Body("world", -1, np.zeros(3), np.array([1.0, 0, 0, 0])))

    # ---- bodies -------------------------------------------------------------------------
    def add_body(self, parent: int = 0, pos=(0, 0, 0), quat=(1, 0, 0, 0), name: str | None = None,
                 mass: float | None = None, com=None, inertia=None) -> int:
        """Add a body attached to ``parent``; returns its index. Without ``mass`` its mass,
        centre of mass and inertia come from its geoms. ``inertia`` is (3,) diagonal or (3, 3),
        about ``com``, in the body frame."""
        if not 0 <= parent < len(self._bodies):
            raise ModelError(f"add_body: parent {parent} does not exist")
        name = name or f"body{len(self._bodies)}"
        if any(b.name == name for b in self._bodies):
            raise ModelError(f"add_body: a body called {name!r} exists already")
        b = _Body(name, parent, np.asarray(pos, float), quat_normalize(quat))
        if mass is not None:
            if not (np.isfinite(mass) and mass > 0):
                raise ModelError(f"body {name!r}: mass must be positive, got {mass}")
            inertia = np.asarray(inertia if inertia is not None else np.zeros(3), float)
            b.mass, b.com = float(mass), np.asarray(com if com is not None else np.zeros(3), float)
            b.inertia = np.diag(inertia) if inertia.shape == (3,) else inertia.reshape(3, 3)
        self._bodies.append(b)
        return len(self._bodies) - 1

    # ---- joints -------------------------------------------------------------------------
    def body_name(self, body: int) -> str:
        """The name of body ``body`` (as given, or the one made for it)."""
        return self._bodies[body].name

    def joint_name(self, joint: int) -> str:
        return self._joints[joint].name

    def add_joint(self, body: int, type: str = "hinge", axis=(0, 0, 1), pos=(0, 0, 0), range=None,
                  damping: float = 0.0, armature: float = 0.0, name: str | None = None) -> int:
        """Add a joint to ``body`` (between it and its parent). ``range`` in radians (hinge) or
        metres (slide); None means unlimited. Several hinges on one body make a multi-axis
        joint, applied in the order they are added (MuJoCo's rule)."""
        if not 0 < body < len(self._bodies):
            raise ModelError(f"add_joint: body {body} does not exist or is the world")
        if type not in JOINT_TYPES:
            raise ModelError(f"add_joint: unknown joint type {type!r}; use {sorted(JOINT_TYPES)}")
        jt = JOINT_TYPES[type]
        name = name or f"joint{len(self._joints)}"
        axis = np.asarray(axis, float)
        if jt in (JNT_HINGE, JNT_SLIDE):
            n = np.linalg.norm(axis)
            if not np.isfinite(n) or n < 1e-9:
                raise ModelError(f"joint {name!r}: axis {list(axis)} has no direction")
            axis = axis / n
        if jt == JNT_FREE and self._bodies[body].parent != 0:
            raise ModelError(f"joint {name!r}: a free joint needs a body whose parent is the world")
        limited = range is not None
        if limited:
            if jt in (JNT_FREE, JNT_BALL):
                raise ModelError(f"joint {name!r}: ranges on {type} joints are not supported")
            lo, hi = float(range[0]), float(range[1])
            if not lo < hi:
                raise ModelError(f"joint {name!r}: range lower {lo} must be below upper {hi}")
            range = (lo, hi)
        j = _Joint(name, body, jt, np.asarray(pos, float), axis, limited, range or (0.0, 0.0),
                   float(damping), float(armature), order=len(self._joints))
        self._joints.append(j)
        return len(self._joints) - 1

    def add_hinge(self, body, axis=(0, 0, 1), **kw) -> int:
        return self.add_joint(body, "hinge", axis=axis, **kw)

    def add_slide(self, body, axis=(0, 0, 1), **kw) -> int:
        return self.add_joint(body, "slide", axis=axis, **kw)

    def add_ball(self, body, **kw) -> int:
        return self.add_joint(body, "ball", **kw)

    def add_free_joint(self, body, name: str | None = None) -> int:
        return self.add_joint(body, "free", name=name)

    # ---- geoms --------------------------------------------------------------------------
    def add_geom(self, body: int, type: str, size=None, pos=(0, 0, 0), quat=(1, 0, 0, 0),
                 mesh: trimesh.Trimesh | None = None, density: float = 1000.0, mass: float | None = None,
                 friction: float = 1.0, contype: int = 1, conaffinity: int = 1,
                 name: str | None = None, rgba=(0.7, 0.7, 0.7, 1.0)) -> int:
        """Add a geom to ``body``. ``type`` is plane, sphere, capsule, cylinder, box, ellipsoid or
        mesh (then ``mesh`` is a closed trimesh in the geom frame). Mass from ``mass`` or else
        ``density`` times the enclosed volume."""
        if not 0 <= body < len(self._bodies):
            raise ModelError(f"add_geom: body {body} does not exist")
        if type not in GEOM_NAMES:
            raise ModelError(f"add_geom: unknown geom type {type!r}; use {sorted(GEOM_NAMES)}")
        gt = GEOM_NAMES[type]
        name = name or f"geom{len(self._geoms)}"
        if gt == GEOM_PLANE and body != 0:
            raise ModelError(f"geom {name!r}: planes are only supported on the world body")
        sz = np.zeros(3)
        props = None
        try:
            if gt == GEOM_MESH:
                if mesh is None:
                    raise ModelError(f"geom {name!r}: a mesh geom needs a mesh")
                props = geo.mesh_mass_props(mesh, where=f"geom {name!r}")
            elif gt != GEOM_PLANE:
                s = np.asarray(size, float).ravel()
                sz[: s.size] = s[:3]
                props = geo.primitive_mass_props(gt, sz)
        except geo.GeometryError as e:
            raise ModelError(str(e)) from None
        if mass is not None and not (np.isfinite(mass) and mass >= 0):
            raise ModelError(f"geom {name!r}: mass must be non-negative, got {mass}")
        if not (np.isfinite(density) and density >= 0):
            raise ModelError(f"geom {name!r}: density must be non-negative, got {density}")
        self._geoms.append(_Geom(name, body, gt, sz, np.asarray(pos, float), quat_normalize(quat), mesh,
                                 float(density), mass, float(friction), int(contype), int(conaffinity),
                                 np.asarray(rgba, float), props))
        return len(self._geoms) - 1

    def add_ground(self, friction: float = 1.0, pos=(0, 0, 0), quat=(1, 0, 0, 0), name="ground") -> int:
        """An infinite plane through ``pos`` with normal along its local z."""
        return self.add_geom(0, "plane", pos=pos, quat=quat, friction=friction, name=name,
                             rgba=(0.8, 0.8, 0.8, 1.0))

    # ---- misc ---------------------------------------------------------------------------
    def add_keyframe(self, name: str, qpos=None, qvel=None, ctrl=None, line: int | None = None) -> None:
        """A named state (None: qpos0, zero velocities and controls); ``line``: its source line."""
        self._keys[name] = {"qpos": qpos, "qvel": qvel, "ctrl": ctrl, "line": line}

    def exclude_contact(self, body1: int, body2: int) -> None:
        """Never collide these two bodies with each other."""
        self._exclude.add((min(body1, body2), max(body1, body2)))

    # ---- compile ------------------------------------------------------------------------
    def finalize(self, self_collision: bool = True, hull_vertices: int = 64) -> Model:
        """Compile into a ``Model``. ``self_collision`` adds contact pairs between geoms of two
        moving bodies that are not parent and child (static geoms, of the world or of bodies
        welded to it, always collide with moving ones); ``hull_vertices`` caps contact
        candidates per mesh geom."""
        nb = len(self._bodies)
        if not np.isfinite(self.timestep) or self.timestep <= 0:
            raise ModelError(f"timestep must be positive, got {self.timestep}")
        # joints ordered by body (stable), like MuJoCo
        order = sorted(range(len(self._joints)), key=lambda i: (self._joints[i].body, i))
        remap = {old: new for new, old in enumerate(order)}
        joints = [self._joints[i] for i in order]
        for j in joints:
            if j.type == JNT_FREE and sum(k.body == j.body for k in joints) > 1:
                raise ModelError(f"joint {j.name!r}: a free joint must be the only joint of its body")
            if j.type == JNT_BALL and sum(k.body == j.body for k in joints) > 1:
                raise ModelError(f"joint {j.name!r}: a ball joint must be the only joint of its body")
        body_jntadr = np.full(nb, -1, int)
        body_jntnum = np.zeros(nb, int)
        body_dofadr = np.full(nb, -1, int)
        body_dofnum = np.zeros(nb, int)
        jnt_qposadr, jnt_dofadr, dof_body, dof_jnt, dof_damp, dof_arm = [], [], [], [], [], []
        qpos0 = []
        nq = nv = 0
        for ji, j in enumerate(joints):
            if body_jntadr[j.body] < 0:
                body_jntadr[j.body] = ji
                body_dofadr[j.body] = nv
            body_jntnum[j.body] += 1
            body_dofnum[j.body] += JNT_NV[j.type]
            jnt_qposadr.append(nq)
            jnt_dofadr.append(nv)
            if j.type == JNT_FREE:
                b = self._bodies[j.body]
                qpos0 += list(b.pos) + list(b.quat)
            elif j.type == JNT_BALL:
                qpos0 += [1.0, 0.0, 0.0, 0.0]
            else:
                qpos0 += [0.0]
            nq += JNT_NQ[j.type]
            for _ in range(JNT_NV[j.type]):
                dof_body.append(j.body)
                dof_jnt.append(ji)
                dof_damp.append(j.damping)
                dof_arm.append(j.armature)
            nv += JNT_NV[j.type]
        body_lastdof = np.full(nb, -1, int)
        dof_parent = np.full(nv, -1, int)
        for bi in range(1, nb):
            p = self._bodies[bi].parent
            prev = body_lastdof[p]
            for d in range(body_dofadr[bi], body_dofadr[bi] + body_dofnum[bi]):
                dof_parent[d] = prev
                prev = d
            body_lastdof[bi] = prev
        mass, ipos, inertia = mass_properties(self._bodies, self._geoms)
        for bi in range(1, nb):
            if body_dofnum[bi] > 0 and subtree_mass(self._bodies, bi, mass) <= 0:
                raise ModelError(f"body {self._bodies[bi].name!r} moves but has no mass")
        geoms = self._geoms
        hulls, hulladr, hullnum, rbound, volume = [], [], [], [], []
        nh = 0
        for g in geoms:
            h = geo.convex_hull_vertices(g.mesh, hull_vertices) if g.type == GEOM_MESH else None
            hulladr.append(nh)
            hullnum.append(0 if h is None else len(h))
            if h is not None:
                hulls.append(h)
                nh += len(h)
            rbound.append(geo.bounding_radius(g.type, g.size, h))
            volume.append(g.props.volume if g.props is not None else 0.0)
        pairs = contact_pairs(self._bodies, self._joints, self._geoms, self._exclude, self_collision, hullnum,
                              self.source)
        acts = self._acts
        keyframes = {k: keyframe_state(k, v, nq, nv, len(acts), qpos0) for k, v in self._keys.items()}

        def arr(x, dt=float, shape=None):
            a = np.asarray(x, dtype=dt)
            if shape is not None:
                a = a.reshape(shape)
            a.setflags(write=False)
            return a

        return Model(
            timestep=float(self.timestep), gravity=arr(self.gravity),
            body_names=tuple(b.name for b in self._bodies),
            body_parent=arr([b.parent for b in self._bodies], int),
            body_pos=arr([b.pos for b in self._bodies]), body_quat=arr([b.quat for b in self._bodies]),
            body_mass=arr(mass), body_ipos=arr(ipos), body_inertia=arr(inertia),
            body_jntadr=arr(body_jntadr, int), body_jntnum=arr(body_jntnum, int),
            body_dofadr=arr(body_dofadr, int), body_dofnum=arr(body_dofnum, int),
            body_lastdof=arr(body_lastdof, int),
            jnt_names=tuple(j.name for j in joints), jnt_type=arr([j.type for j in joints], int),
            jnt_body=arr([j.body for j in joints], int), jnt_qposadr=arr(jnt_qposadr, int),
            jnt_dofadr=arr(jnt_dofadr, int), jnt_pos=arr([j.pos for j in joints], shape=(-1, 3)),
            jnt_axis=arr([j.axis for j in joints], shape=(-1, 3)),
            jnt_limited=arr([j.limited for j in joints], int),
            jnt_range=arr([j.range for j in joints], shape=(-1, 2)),
            dof_body=arr(dof_body, int), dof_jnt=arr(dof_jnt, int), dof_parent=arr(dof_parent, int),
            dof_damping=arr(dof_damp), dof_armature=arr(dof_arm),
            geom_names=tuple(g.name for g in geoms), geom_type=arr([g.type for g in geoms], int),
            geom_body=arr([g.body for g in geoms], int), geom_pos=arr([g.pos for g in geoms], shape=(-1, 3)),
            geom_quat=arr([g.quat for g in geoms], shape=(-1, 4)),
            geom_size=arr([g.size for g in geoms], shape=(-1, 3)),
            geom_friction=arr([g.friction for g in geoms]),
            geom_contype=arr([g.contype for g in geoms], int),
            geom_conaffinity=arr([g.conaffinity for g in geoms], int),
            geom_rbound=arr(rbound), geom_hulladr=arr(hulladr, int), geom_hullnum=arr(hullnum, int),
            geom_rgba=arr([g.rgba for g in geoms], shape=(-1, 4)), geom_volume=arr(volume),
            hull_vert=arr(np.concatenate(hulls) if hulls else np.zeros((0, 3))),
            geom_mesh=tuple(g.mesh for g in geoms),
            pair_kind=arr([p[0] for p in pairs], int), pair_geom1=arr([p[1] for p in pairs], int),
            pair_geom2=arr([p[2] for p in pairs], int), pair_slotadr=arr([p[3] for p in pairs], int),
            pair_slotnum=arr([p[4] for p in pairs], int), pair_self=arr([p[5] for p in pairs], int),
            act_names=tuple(a.name for a in acts), act_type=arr([a.type for a in acts], int),
            act_jnt=arr([remap[a.joint] if a.joint >= 0 else -1 for a in acts], int),
            act_gear=arr([a.gear for a in acts]),
            act_kp=arr([a.kp for a in acts]), act_kv=arr([a.kv for a in acts]),
            act_ctrllimited=arr([a.ctrlrange is not None for a in acts], int),
            act_ctrlrange=arr([a.ctrlrange or (0.0, 0.0) for a in acts], shape=(-1, 2)),
            act_forcelimited=arr([a.forcerange is not None for a in acts], int),
            act_forcerange=arr([a.forcerange or (0.0, 0.0) for a in acts], shape=(-1, 2)),
            act_body=arr([a.body for a in acts], int), act_site=arr([a.site for a in acts], shape=(-1, 3)),
            act_axis=arr([a.axis for a in acts], shape=(-1, 3)), act_torque=arr([a.torque for a in acts]),
            ray_names=tuple(r[0] for r in self._rays), ray_body=arr([r[1] for r in self._rays], int),
            ray_pos=arr([r[2] for r in self._rays], shape=(-1, 3)),
            ray_axis=arr([r[3] for r in self._rays], shape=(-1, 3)),
            ray_cutoff=arr([r[4] for r in self._rays]),
            qpos0=arr(qpos0), keyframes=keyframes, source=self.source)


__all__ = ["ModelBuilder", "ModelError", "JOINT_TYPES"]
