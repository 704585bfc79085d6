"""Reading MJCF XML for the loader (tiphys.mjcf): elements with their source lines, numbers and
orientations with checks, default classes, and the attributes tiphys supports. Every problem is
an MJCFError ``file:line: problem``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from xml.parsers import expat

import numpy as np

from .rotations import axis_angle_quat, euler_quat, mat_to_quat, quat_normalize, zaxis_quat


class MJCFError(ValueError):
    """A malformed or unsupported MJCF file; the message is ``file:line: problem``."""


_VISUAL = {"name", "class", "rgba", "material", "group", "user"}
_ORIENT = {"quat", "euler", "axisangle", "zaxis", "xyaxes"}
_ALLOWED = {
    "geom": _VISUAL | _ORIENT | {"type", "size", "fromto", "pos", "density", "mass", "friction", "contype",
                                  "conaffinity", "condim", "mesh", "margin"},
    "joint": _VISUAL | {"type", "axis", "pos", "range", "limited", "damping", "armature", "stiffness",
                        "frictionloss", "ref", "springref"},
    "position": _VISUAL | {"joint", "kp", "kv", "ctrlrange", "ctrllimited", "forcerange", "forcelimited", "gear"},
    "motor": _VISUAL | {"joint", "gear", "ctrlrange", "ctrllimited", "forcerange", "forcelimited"},
    "mesh": {"name", "class", "file", "scale"},
    "body": _VISUAL | _ORIENT | {"pos", "childclass", "mocap"},
    "inertial": _ORIENT | {"pos", "mass", "diaginertia", "fullinertia"},
    "freejoint": {"name", "group"},
    "key": {"name", "qpos", "qvel", "ctrl", "time", "act", "mpos", "mquat"},
    "exclude": {"name", "body1", "body2"},
}
IGNORED_ELEMENTS = {"site", "camera", "light", "texture", "material", "sensor", "visual", "statistic",
                     "size", "hfield_visual"}
# attributes whose presence is fine only at these values (they would change the physics otherwise)
_NEUTRAL = {"stiffness": "0", "frictionloss": "0", "ref": "0", "springref": "0", "margin": "0",
            "mocap": "false"}


class _El(ET.Element):
    """An element that remembers its source line."""

    sourceline = None


class MJCFReader:
    """The XML side of loading: ``root`` (the parsed <mujoco>), the compiler's angle unit and euler
    sequence, the default classes; subclasses add the element handlers."""

    def __init__(self, path: str, text: str):
        self.path = path
        self.root = self._parse(text)
        self.angle_deg = True
        self.eulerseq = "xyz"
        self.defaults: dict = {}

    # ---- errors and parsing -------------------------------------------------------------
    def err(self, el, msg):
        line = getattr(el, "sourceline", None)
        where = f"{self.path}:{line}" if line else self.path
        return MJCFError(f"{where}: {msg}")

    def _parse(self, text):
        stack, out = [], []
        parser = expat.ParserCreate()

        def start(tag, attrs):
            el = _El(tag, attrs)
            el.sourceline = parser.CurrentLineNumber
            (stack[-1].append(el) if stack else out.append(el))
            stack.append(el)

        parser.StartElementHandler = start
        parser.EndElementHandler = lambda tag: stack.pop()
        try:
            parser.Parse(text, True)
        except expat.ExpatError as e:
            raise MJCFError(f"{self.path}:{e.lineno}: malformed XML ({expat.ErrorString(e.code)})") from None
        root = out[0]
        if root.tag != "mujoco":
            raise MJCFError(f"{self.path}:{root.sourceline}: root element is <{root.tag}>, expected <mujoco>")
        return root

    def floats(self, el, key, n=None, default=None):
        v = el.get(key)
        if v is None:
            return default
        try:
            a = np.array([float(x) for x in v.split()])
        except ValueError:
            raise self.err(el, f"<{el.tag}> attribute {key}={v!r} is not a list of numbers") from None
        if n is not None and a.size != n:
            raise self.err(el, f"<{el.tag}> attribute {key} needs {n} numbers, got {a.size}")
        if not np.all(np.isfinite(a)):
            raise self.err(el, f"<{el.tag}> attribute {key}={v!r} is not finite")
        return a

    def num(self, el, key, default=None):
        a = self.floats(el, key, 1)
        return default if a is None else float(a[0])

    def check_attrs(self, el, tag=None):
        tag = tag or el.tag
        allowed = _ALLOWED.get(tag, set())
        for k, v in el.attrib.items():
            if k not in allowed:
                raise self.err(el, f"<{el.tag}> attribute {k!r} is not supported by tiphys")
            if k in _NEUTRAL and v.strip().lower() not in (_NEUTRAL[k], "0.0", "0 0", "false"):
                raise self.err(el, f"<{el.tag}> attribute {k}={v!r} is not supported by tiphys "
                                   f"(only {_NEUTRAL[k]})")

    def with_defaults(self, el, tag, cls):
        """Attributes of ``el`` over those of its default class for ``tag``."""
        merged = dict(self.defaults.get(cls, {}).get(tag, {}))
        merged.update(el.attrib)
        out = _El(el.tag, merged)
        out.sourceline = getattr(el, "sourceline", None)
        self.check_attrs(out, tag)
        return out

    def angle(self, a):
        return np.deg2rad(a) if self.angle_deg else a

    def orientation(self, el):
        keys = [k for k in _ORIENT if el.get(k) is not None]
        if len(keys) > 1:
            raise self.err(el, f"<{el.tag}> has more than one orientation ({', '.join(sorted(keys))})")
        if not keys:
            return np.array([1.0, 0, 0, 0])
        k = keys[0]
        if k == "quat":
            q = self.floats(el, "quat", 4)
            try:
                return quat_normalize(q)
            except ValueError as e:
                raise self.err(el, str(e)) from None
        if k == "euler":
            return euler_quat(self.angle(self.floats(el, "euler", 3)), self.eulerseq)
        if k == "axisangle":
            a = self.floats(el, "axisangle", 4)
            return axis_angle_quat(a[:3], self.angle(a[3]))
        if k == "zaxis":
            return zaxis_quat(self.floats(el, "zaxis", 3))
        xy = self.floats(el, "xyaxes", 6)
        x = xy[:3] / np.linalg.norm(xy[:3])
        y = xy[3:] - x * (x @ xy[3:])
        y /= np.linalg.norm(y)
        return mat_to_quat(np.stack([x, y, np.cross(x, y)], axis=1))
