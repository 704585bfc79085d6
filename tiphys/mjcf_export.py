"""Write a tiphys Model as MJCF that both tiphys.load_mjcf and MuJoCo load with the same bodies,
masses (explicit <inertial>), joints, ranges, actuators and keyframes. Mesh geoms are written as
STL files beside the XML."""

from __future__ import annotations

import os
from xml.sax.saxutils import quoteattr

import numpy as np

from .layout import ACT_POSITION, ACT_THRUST, ACT_VELOCITY, GEOM_MESH, GEOM_PLANE, JNT_FREE
from .rotations import mat_to_quat

_GEOM = {0: "plane", 2: "sphere", 3: "capsule", 4: "ellipsoid", 5: "cylinder", 6: "box", 7: "mesh"}
_JOINT = {1: "ball", 2: "slide", 3: "hinge"}
_SIZE_N = {"plane": 3, "sphere": 1, "capsule": 2, "cylinder": 2, "ellipsoid": 3, "box": 3, "mesh": 0}


def _f(a) -> str:
    return " ".join(f"{float(x):.10g}" for x in np.ravel(a))


def save_mjcf(model, directory: str, name: str = "model") -> str:
    """Write ``directory/name.xml`` (and mesh files); returns the XML path. Written atomically."""
    m = model
    order, stack = [], [0]
    kids = {b: [c for c in range(1, m.nbody) if m.body_parent[c] == b] for b in range(m.nbody)}
    while stack:
        b = stack.pop()
        order.append(b)
        stack.extend(reversed(kids[b]))
    if order != list(range(m.nbody)):
        raise ValueError("save_mjcf: bodies are not in depth-first order (MuJoCo's), so MuJoCo would number them "
                         "differently; add each body's subtree before its next sibling")
    thrusts = [m.act_names[u] for u in range(m.nu) if m.act_type[u] == ACT_THRUST]
    if thrusts:
        raise ValueError(f"save_mjcf: thrust actuator(s) {', '.join(thrusts)} have no MJCF form (MuJoCo's site "
                         "actuators are linear in their control, a rotor's thrust is quadratic in its speed)")
    os.makedirs(directory, exist_ok=True)
    lines = [f'<mujoco model={quoteattr(name)}>',
             '  <compiler angle="radian" autolimits="true"/>',
             f'  <option timestep="{m.timestep:.10g}" gravity="{_f(m.gravity)}"/>']
    meshes = [g for g in range(m.ngeom) if m.geom_type[g] == GEOM_MESH]
    if meshes:
        lines.append("  <asset>")
        for g in meshes:
            fname = f"{m.geom_names[g]}.stl"
            tmp = os.path.join(directory, fname + ".tmp")
            m.geom_mesh[g].export(tmp, file_type="stl")
            os.replace(tmp, os.path.join(directory, fname))
            lines.append(f'    <mesh name={quoteattr(m.geom_names[g])} file={quoteattr(fname)}/>')
        lines.append("  </asset>")
    children = kids

    def geoms(b, ind):
        for g in range(m.ngeom):
            if m.geom_body[g] != b:
                continue
            t = _GEOM[int(m.geom_type[g])]
            attrs = [f"name={quoteattr(m.geom_names[g])}", f'type="{t}"']
            if t == "plane":
                attrs.append('size="0 0 1"')
            elif t == "mesh":
                attrs.append(f"mesh={quoteattr(m.geom_names[g])}")
            else:
                attrs.append(f'size="{_f(m.geom_size[g][:_SIZE_N[t]])}"')
            attrs += [f'pos="{_f(m.geom_pos[g])}"', f'quat="{_f(m.geom_quat[g])}"',
                      f'friction="{m.geom_friction[g]:.10g}"', f'contype="{m.geom_contype[g]}"',
                      f'conaffinity="{m.geom_conaffinity[g]}"', f'rgba="{_f(m.geom_rgba[g])}"']
            if m.geom_type[g] != GEOM_PLANE:
                attrs.append('mass="0"')  # the body's <inertial> carries the mass
            lines.append(f"{ind}<geom {' '.join(attrs)}/>")

    def body(b, ind):
        lines.append(f'{ind}<body name={quoteattr(m.body_names[b])} pos="{_f(m.body_pos[b])}" '
                     f'quat="{_f(m.body_quat[b])}">')
        I = m.body_inertia[b]
        w, V = np.linalg.eigh(I)
        if np.linalg.det(V) < 0:
            V[:, 0] = -V[:, 0]
        lines.append(f'{ind}  <inertial pos="{_f(m.body_ipos[b])}" quat="{_f(mat_to_quat(V))}" '
                     f'mass="{m.body_mass[b]:.12g}" diaginertia="{_f(np.maximum(w, 1e-12))}"/>')
        for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b]):
            if m.jnt_type[j] == JNT_FREE:
                lines.append(f"{ind}  <freejoint name={quoteattr(m.jnt_names[j])}/>")
                continue
            attrs = [f"name={quoteattr(m.jnt_names[j])}", f'type="{_JOINT[int(m.jnt_type[j])]}"',
                     f'pos="{_f(m.jnt_pos[j])}"', f'axis="{_f(m.jnt_axis[j])}"',
                     f'damping="{m.dof_damping[m.jnt_dofadr[j]]:.10g}"',
                     f'armature="{m.dof_armature[m.jnt_dofadr[j]]:.10g}"']
            if m.jnt_limited[j]:
                attrs.append(f'range="{_f(m.jnt_range[j])}"')
            lines.append(f"{ind}  <joint {' '.join(attrs)}/>")
        geoms(b, ind + "  ")
        for c in children[b]:
            body(c, ind + "  ")
        lines.append(f"{ind}</body>")

    lines.append("  <worldbody>")
    geoms(0, "    ")
    for c in children[0]:
        body(c, "    ")
    lines.append("  </worldbody>")
    if m.nu:
        lines.append("  <actuator>")
        for u in range(m.nu):
            attrs = [f"name={quoteattr(m.act_names[u])}", f"joint={quoteattr(m.jnt_names[m.act_jnt[u]])}",
                     f'gear="{m.act_gear[u]:.10g}"']
            if m.act_ctrllimited[u]:
                attrs.append(f'ctrlrange="{_f(m.act_ctrlrange[u])}"')
            if m.act_forcelimited[u]:
                attrs.append(f'forcerange="{_f(m.act_forcerange[u])}"')
            if m.act_type[u] == ACT_POSITION:
                attrs += [f'kp="{m.act_kp[u]:.10g}"', f'kv="{m.act_kv[u]:.10g}"']
                lines.append(f"    <position {' '.join(attrs)}/>")
            elif m.act_type[u] == ACT_VELOCITY:
                attrs.append(f'kv="{m.act_kv[u]:.10g}"')
                lines.append(f"    <velocity {' '.join(attrs)}/>")
            else:
                lines.append(f"    <motor {' '.join(attrs)}/>")
        lines.append("  </actuator>")
    if m.keyframes:
        lines.append("  <keyframe>")
        for k, v in m.keyframes.items():
            lines.append(f'    <key name={quoteattr(k)} qpos="{_f(v["qpos"])}" qvel="{_f(v["qvel"])}"'
                         + (f' ctrl="{_f(v["ctrl"])}"' if m.nu else "") + "/>")
        lines.append("  </keyframe>")
    lines.append("</mujoco>")
    path = os.path.join(directory, f"{name}.xml")
    tmp = path + f".tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, path)
    return path
