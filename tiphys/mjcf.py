"""Load a documented subset of MuJoCo's MJCF into a tiphys Model.

Supported (see docs/physics.md for the full list): ``compiler`` (angle, meshdir, eulerseq,
autolimits), ``option`` (timestep, gravity, integrator), ``default`` classes (geom, joint, mesh,
position, motor), ``asset/mesh`` (STL/OBJ/PLY through trimesh), ``worldbody`` with planes and
static geoms, ``body`` (pos, quat, euler, axisangle, zaxis, childclass), ``inertial``, geoms
box/sphere/capsule/cylinder/ellipsoid/mesh/plane (size or fromto, density or mass, friction,
contype/conaffinity, condim 1 or 3), joints hinge/ball/slide/free and ``freejoint``, ``keyframe``,
actuators ``position`` and ``motor``, ``contact/exclude``. Purely visual things (materials,
textures, lights, cameras, sites, sensors, rgba) are read and ignored. Anything else that would
change the physics is an error naming the element or attribute and its line.
"""

from __future__ import annotations

import os

import numpy as np

from .builder import ModelBuilder, ModelError
from .mjcf_read import IGNORED_ELEMENTS, MJCFError, MJCFReader
from .model import Model
from .rotations import quat_mul, zaxis_quat


class _Loader(MJCFReader):
    def __init__(self, path: str, text: str, base: str):
        super().__init__(path, text)
        self.base = base
        self.meshdir = base
        self.autolimits = True
        self.meshes: dict = {}
        self.builder = ModelBuilder(source=path)
        self.body_ids: dict = {"world": 0}
        self.joint_ids: dict = {}
        self.n_keys = 0

    # ---- sections -----------------------------------------------------------------------
    def load(self):
        handlers = {"compiler": self.compiler, "option": self.option, "default": self.default_section,
                    "asset": self.asset, "worldbody": self.worldbody, "actuator": self.actuator,
                    "keyframe": self.keyframe, "contact": self.contact}
        order = ["compiler", "option", "default", "asset", "worldbody", "contact", "actuator", "keyframe"]
        for el in self.root:
            if el.tag not in handlers and el.tag not in IGNORED_ELEMENTS:
                raise self.err(el, f"element <{el.tag}> is not supported by tiphys")
        for tag in order:
            for el in self.root.findall(tag):
                handlers[tag](el)
        try:
            return self.builder.finalize()
        except ModelError as e:
            line = getattr(e, "line", None)
            raise MJCFError(f"{self.path}:{line}: {e}" if line else f"{self.path}: {e}") from None

    def compiler(self, el):
        for k, v in el.attrib.items():
            if k == "angle":
                if v not in ("degree", "radian"):
                    raise self.err(el, f"compiler angle={v!r}: use degree or radian")
                self.angle_deg = v == "degree"
            elif k == "meshdir":
                self.meshdir = os.path.join(self.base, v)
            elif k == "eulerseq":
                if len(v) != 3 or any(c not in "xyzXYZ" for c in v):
                    raise self.err(el, f"compiler eulerseq={v!r} is not a sequence of three axes")
                self.eulerseq = v
            elif k == "autolimits":
                self.autolimits = v.lower() == "true"
            elif k in ("texturedir", "assetdir", "inertiafromgeom", "boundmass", "boundinertia"):
                if k == "assetdir":
                    self.meshdir = os.path.join(self.base, v)
            else:
                raise self.err(el, f"compiler attribute {k!r} is not supported by tiphys")

    def option(self, el):
        for k in el.attrib:
            if k not in ("timestep", "gravity", "integrator", "iterations", "solver", "cone", "jacobian"):
                raise self.err(el, f"option attribute {k!r} is not supported by tiphys")
        self.builder.timestep = self.num(el, "timestep", self.builder.timestep)
        g = self.floats(el, "gravity", 3)
        if g is not None:
            self.builder.gravity = tuple(g)
        if len(el):
            raise self.err(el[0], f"<option> child <{el[0].tag}> is not supported by tiphys")

    def default_section(self, el, parent="main"):
        cls = el.get("class", "main")
        base = {t: dict(a) for t, a in self.defaults.get(parent, {}).items()} if cls != parent else {}
        self.defaults[cls] = base
        for child in el:
            if child.tag == "default":
                self.default_section(child, cls)
            elif child.tag in ("geom", "joint", "position", "motor", "mesh"):
                self.check_attrs(child)
                base.setdefault(child.tag, {}).update(child.attrib)
            elif child.tag not in IGNORED_ELEMENTS:
                raise self.err(child, f"<default> child <{child.tag}> is not supported by tiphys")

    def asset(self, el):
        for child in el:
            if child.tag in ("texture", "material"):
                continue
            if child.tag != "mesh":
                raise self.err(child, f"asset <{child.tag}> is not supported by tiphys")
            m = self.with_defaults(child, "mesh", child.get("class", "main"))
            f = m.get("file")
            if f is None:
                raise self.err(child, "<mesh> needs a file attribute")
            name = m.get("name") or os.path.splitext(os.path.basename(f))[0]
            path = os.path.join(self.meshdir, f)
            if not os.path.isfile(path):
                raise self.err(child, f"mesh file {path} not found")
            import trimesh  # here: a file without meshes is read without it

            try:
                mesh = trimesh.load(path, force="mesh", process=True)
            except Exception as e:  # noqa: BLE001 - trimesh raises many types
                raise self.err(child, f"mesh file {path} could not be read: {e}") from None
            sc = self.floats(m, "scale", 3)
            if sc is not None:
                mesh.apply_scale(sc)
            self.meshes[name] = mesh

    def worldbody(self, el):
        self.body_children(el, 0, "main")

    def body_children(self, el, body, cls):
        for child in el:
            if child.tag == "body":
                self.body(child, body, cls)
            elif child.tag == "geom":
                self.geom(child, body, cls)
            elif child.tag == "joint":
                if body == 0:
                    raise self.err(child, "the world body cannot have joints")
                self.joint(child, body, cls)
            elif child.tag == "freejoint":
                if body == 0:
                    raise self.err(child, "the world body cannot have joints")
                self.check_attrs(child)
                self.joint_ids[child.get("name") or f"joint{len(self.joint_ids)}"] = self.builder.add_free_joint(
                    body, name=child.get("name"))
            elif child.tag == "inertial":
                pass  # read by body()
            elif child.tag not in IGNORED_ELEMENTS:
                raise self.err(child, f"element <{child.tag}> inside a body is not supported by tiphys")

    def body(self, el, parent, cls):
        self.check_attrs(el, "body")
        cls = el.get("childclass", cls)
        name = el.get("name")
        if name in self.body_ids:
            raise self.err(el, f"duplicate body name {name!r}")
        kw = {}
        inertial = el.find("inertial")
        if inertial is not None:
            self.check_attrs(inertial)
            mass = self.num(inertial, "mass")
            if mass is None:
                raise self.err(inertial, "<inertial> needs a mass")
            R = _quat_mat(self.orientation(inertial))
            di = self.floats(inertial, "diaginertia", 3)
            fi = self.floats(inertial, "fullinertia", 6)
            if (di is None) == (fi is None):
                raise self.err(inertial, "<inertial> needs exactly one of diaginertia and fullinertia")
            I = np.diag(di) if di is not None else np.array(
                [[fi[0], fi[3], fi[4]], [fi[3], fi[1], fi[5]], [fi[4], fi[5], fi[2]]])
            kw = dict(mass=mass, com=self.floats(inertial, "pos", 3, np.zeros(3)), inertia=R @ I @ R.T)
        try:
            b = self.builder.add_body(parent, pos=self.floats(el, "pos", 3, np.zeros(3)),
                                      quat=self.orientation(el), name=name, **kw)
        except ModelError as e:
            raise self.err(el, str(e)) from None
        self.body_ids[self.builder.body_name(b)] = b
        self.body_children(el, b, cls)

    def geom(self, el, body, cls):
        g = self.with_defaults(el, "geom", el.get("class", cls))
        gtype = g.get("type", "sphere")
        size = self.floats(g, "size", None, np.zeros(0))
        pos = self.floats(g, "pos", 3, np.zeros(3))
        quat = self.orientation(g)
        fromto = self.floats(g, "fromto", 6)
        if fromto is not None:
            if gtype not in ("capsule", "cylinder", "box", "ellipsoid"):
                raise self.err(el, f"fromto is not allowed on a {gtype} geom")
            a, b = fromto[:3], fromto[3:]
            L = np.linalg.norm(b - a)
            if L < 1e-9:
                raise self.err(el, "fromto has zero length")
            pos, quat = (a + b) / 2, zaxis_quat(b - a)
            if gtype in ("capsule", "cylinder"):
                size = np.array([size[0], L / 2])
            else:
                size = np.array([size[0], size[1] if size.size > 1 else size[0], L / 2])
        need = {"sphere": 1, "capsule": 2, "cylinder": 2, "box": 3, "ellipsoid": 3, "plane": 0, "mesh": 0}
        if gtype not in need:
            raise self.err(el, f"geom type {gtype!r} is not supported by tiphys")
        if size.size < need[gtype]:
            raise self.err(el, f"{gtype} geom needs {need[gtype]} size values, got {size.size}")
        mesh = None
        if gtype == "mesh":
            mname = g.get("mesh")
            if mname not in self.meshes:
                raise self.err(el, f"geom refers to mesh {mname!r}, which is not in <asset>")
            mesh = self.meshes[mname]
        fr = self.floats(g, "friction", None, np.array([1.0]))
        condim = int(self.num(g, "condim", 3))
        if condim not in (1, 3):
            raise self.err(el, f"condim={condim} is not supported by tiphys (1 or 3)")
        try:
            self.builder.add_geom(
                body, gtype, size=size, pos=pos, quat=quat, mesh=mesh, density=self.num(g, "density", 1000.0),
                mass=self.num(g, "mass"), friction=0.0 if condim == 1 else float(fr[0]),
                contype=int(self.num(g, "contype", 1)), conaffinity=int(self.num(g, "conaffinity", 1)),
                name=g.get("name"), rgba=self.floats(g, "rgba", 4, np.array([0.5, 0.5, 0.5, 1.0])))
        except ModelError as e:
            raise self.err(el, str(e)) from None

    def joint(self, el, body, cls):
        j = self.with_defaults(el, "joint", el.get("class", cls))
        jtype = j.get("type", "hinge")
        rng = self.floats(j, "range", 2)
        limited = j.get("limited", "auto").lower()
        is_limited = (rng is not None and self.autolimits) if limited == "auto" else limited == "true"
        if is_limited and rng is None:
            raise self.err(el, "joint is limited but has no range")
        if is_limited and jtype == "hinge":
            rng = self.angle(rng)
        try:
            jid = self.builder.add_joint(
                body, jtype, axis=self.floats(j, "axis", 3, np.array([0, 0, 1.0])),
                pos=self.floats(j, "pos", 3, np.zeros(3)), range=rng if is_limited else None,
                damping=self.num(j, "damping", 0.0), armature=self.num(j, "armature", 0.0), name=j.get("name"))
        except ModelError as e:
            raise self.err(el, str(e)) from None
        self.joint_ids[self.builder.joint_name(jid)] = jid

    def actuator(self, el):
        for child in el:
            if child.tag not in ("position", "motor"):
                raise self.err(child, f"actuator <{child.tag}> is not supported by tiphys (position, motor)")
            a = self.with_defaults(child, child.tag, child.get("class", "main"))
            jn = a.get("joint")
            if jn not in self.joint_ids:
                raise self.err(child, f"actuator refers to joint {jn!r}, which does not exist")
            ranges = {}
            for key in ("ctrl", "force"):
                r = self.floats(a, f"{key}range", 2)
                lim = a.get(f"{key}limited", "auto").lower()
                on = (r is not None and self.autolimits) if lim == "auto" else lim == "true"
                if on and r is None:
                    raise self.err(child, f"{key}limited needs a {key}range")
                ranges[key] = r if on else None
            gear = self.floats(a, "gear", None, np.array([1.0]))
            if np.any(gear[1:] != 0):
                raise self.err(child, "only the first gear component is supported by tiphys")
            try:
                if child.tag == "position":
                    self.builder.add_position_actuator(
                        self.joint_ids[jn], kp=self.num(a, "kp", 1.0), kv=self.num(a, "kv", 0.0),
                        ctrlrange=ranges["ctrl"], forcerange=ranges["force"], gear=float(gear[0]),
                        name=a.get("name"))
                else:
                    self.builder.add_motor(self.joint_ids[jn], gear=float(gear[0]), ctrlrange=ranges["ctrl"],
                                           forcerange=ranges["force"], name=a.get("name"))
            except ModelError as e:
                raise self.err(child, str(e)) from None

    def keyframe(self, el):
        for child in el:
            if child.tag != "key":
                raise self.err(child, f"<keyframe> child <{child.tag}> is not supported")
            self.check_attrs(child)
            name = child.get("name") or f"key{self.n_keys}"
            self.n_keys += 1
            self.builder.add_keyframe(name, qpos=self.floats(child, "qpos"), qvel=self.floats(child, "qvel"),
                                      ctrl=self.floats(child, "ctrl"), line=getattr(child, "sourceline", None))

    def contact(self, el):
        for child in el:
            if child.tag != "exclude":
                raise self.err(child, f"<contact> child <{child.tag}> is not supported by tiphys")
            self.check_attrs(child)
            b1, b2 = child.get("body1"), child.get("body2")
            for b in (b1, b2):
                if b not in self.body_ids:
                    raise self.err(child, f"exclude refers to body {b!r}, which does not exist")
            self.builder.exclude_contact(self.body_ids[b1], self.body_ids[b2])


def _quat_mat(q):
    from .rotations import quat_to_mat
    return quat_to_mat(q)


def load_mjcf(source: str) -> Model:
    """Load an MJCF file (a path) or an MJCF string (starting with '<')."""
    if source.lstrip().startswith("<"):
        path, text, base = "<string>", source, os.getcwd()
    else:
        path = str(source)
        if not os.path.isfile(path):
            raise MJCFError(f"{path}: file not found")
        with open(path, encoding="utf-8") as f:
            text = f.read()
        base = os.path.dirname(os.path.abspath(path))
    return _Loader(path, text, base).load()


__all__ = ["load_mjcf", "MJCFError", "quat_mul"]
