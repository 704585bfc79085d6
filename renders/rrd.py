"""Rollouts as Rerun recordings (``.rrd``), to scrub and turn a run in 3-D in Rerun's viewer.

``write_rrd(recs, path)`` logs recordings of ``renders.recording`` (one or several worlds) on one
timeline ``time`` (s of simulated time, one row per control period):

- ``world/ground`` and, in water, ``world/water`` (the surface): static boxes;
- ``world/dog{k}/{body}``: every body's pose (Transform3D, translation m and rotation), with
  ``.../{geom}`` beneath it, each geom's shape in its body frame (capsules, ellipsoids, boxes,
  cylinders; spheres as ellipsoids), static;
- ``world/dog{k}/light``: the light (a point);
- ``dog{k}/cpg/{LF,RF,LH,RH}/{x,y}``, ``dog{k}/sensors/{i}``, ``dog{k}/fitness``: scalars over time;
- ``dog{k}/events``: text entries, such as a composition's switches between behaviours
  (``events``: per world a list of (time s, text)).

The viewer opens it with ``rerun FILE.rrd``. ``read_poses`` reads the body poses back (tests,
scripts). Needs ``rerun-sdk`` (the ``rerun`` extra: ``pip install -e '.[rerun]'``).
"""

from __future__ import annotations

import os

import numpy as np

from tiphys.layout import GEOM_BOX, GEOM_CAPSULE, GEOM_CYLINDER, GEOM_ELLIPSOID, GEOM_PLANE, GEOM_SPHERE

LEGS = ("LF", "RF", "LH", "RH")
GROUND_HALF = (10.0, 10.0, 0.005)  # the ground's box, m (its top at z = 0)


def _rerun():
    try:
        import rerun as rr
    except ImportError:
        raise RuntimeError("Rerun recordings need rerun-sdk: pip install -e '.[rerun]'") from None
    return rr


def _xyzw(q_wxyz) -> np.ndarray:
    q = np.asarray(q_wxyz, float)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def _shape(rr, gtype: int, size):
    """The archetype drawing one geom in its own frame (None for planes and meshes)."""
    if gtype == GEOM_CAPSULE:  # Rerun's capsule runs from its origin along +z: centre it
        r, half = float(size[0]), float(size[1])
        return rr.Capsules3D(lengths=[2 * half], radii=[r], translations=[[0.0, 0.0, -half]])
    if gtype == GEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], fill_mode="solid")
    if gtype == GEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[list(size[:3])], fill_mode="solid")
    if gtype == GEOM_BOX:
        return rr.Boxes3D(half_sizes=[list(size[:3])], fill_mode="solid")
    if gtype == GEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2 * float(size[1])], radii=[float(size[0])])
    return None


def _log_model(rr, rec, model, root: str) -> list:
    """Static: every body's geoms under ``root/{body}``; returns the body entity paths (index = body)."""
    names = [rr.escape_entity_path_part(n or f"body{b}") for b, n in enumerate(model.body_names)]
    paths = [f"{root}/{n}" for n in names]
    for g in range(model.ngeom):
        b = int(model.geom_body[g])
        gtype = int(model.geom_type[g])
        if b == 0 or gtype == GEOM_PLANE:
            continue
        shape = _shape(rr, gtype, model.geom_size[g])
        if shape is None:
            continue
        gname = rr.escape_entity_path_part(model.geom_names[g] or f"geom{g}")
        path = f"{paths[b]}/{gname}"
        rec.log(path, rr.Transform3D(translation=model.geom_pos[g],
                                     quaternion=rr.Quaternion(xyzw=_xyzw(model.geom_quat[g]))), static=True)
        rec.log(path, shape, static=True)
    return paths


def write_rrd(recs, path: str, name: str = "dogevo", events=None) -> str:
    """Write one or several recordings (renders.recording dicts with their ``model``) to ``path``
    (atomically); ``events``: per recording, [(time s, text), ...] logged as text entries."""
    rr = _rerun()
    recs = [recs] if isinstance(recs, dict) else list(recs)
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise FileNotFoundError(f"{path}: its folder {d} does not exist")
    tmp = f"{path}.tmp{os.getpid()}.rrd"
    stream = rr.RecordingStream(application_id=name)
    stream.save(tmp)
    stream.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    stream.log("world/ground", rr.Boxes3D(half_sizes=[GROUND_HALF], centers=[[0.0, 0.0, -GROUND_HALF[2]]],
                                          colors=[[150, 150, 140]], fill_mode="solid"), static=True)
    if recs and recs[0].get("water_level") is not None:
        level = float(recs[0]["water_level"])
        stream.log("world/water", rr.Boxes3D(half_sizes=[[GROUND_HALF[0], GROUND_HALF[1], 0.0005]],
                                             centers=[[0.0, 0.0, level]], colors=[[60, 120, 220, 90]],
                                             fill_mode="solid"), static=True)
    for k, rec in enumerate(recs):
        t = np.asarray(rec["t"], float)
        times = [rr.TimeColumn("time", duration=t)]
        paths = _log_model(rr, stream, rec["model"], f"world/dog{k}")
        pos, quat = np.asarray(rec["body_pos"], float), _xyzw(rec["body_quat"])
        for b, p in enumerate(paths):
            if b == 0:
                continue
            stream.send_columns(p, indexes=times, columns=rr.Transform3D.columns(translation=pos[:, b],
                                                                                 quaternion=quat[:, b]))
        stream.send_columns(f"world/dog{k}/light", indexes=times,
                            columns=rr.Points3D.columns(positions=np.asarray(rec["light_pos"], float),
                                                        radii=np.full(len(t), 0.03)))
        cpg = np.asarray(rec["cpg"], float)
        for i, leg in enumerate(LEGS):
            for j, axis in enumerate("xy"):
                stream.send_columns(f"dog{k}/cpg/{leg}/{axis}", indexes=times,
                                    columns=rr.Scalars.columns(scalars=cpg[:, j * 4 + i]))
        sens = np.asarray(rec["sensors"], float)
        for i in range(sens.shape[1]):
            stream.send_columns(f"dog{k}/sensors/{i}", indexes=times, columns=rr.Scalars.columns(scalars=sens[:, i]))
        stream.send_columns(f"dog{k}/fitness", indexes=times,
                            columns=rr.Scalars.columns(scalars=np.asarray(rec["fitness"], float)))
        for when, text in (events[k] if events else ()):
            stream.set_time("time", duration=float(when))
            stream.log(f"dog{k}/events", rr.TextLog(text))
    stream.flush()
    stream.disconnect()
    os.replace(tmp, path)
    return path


def read_poses(path: str) -> dict:
    """``{entity path: (times s (T,), translations (T, 3), quaternions wxyz (T, 4))}`` of every body
    pose logged over time in ``path`` (a write_rrd file)."""
    _rerun()
    from rerun.chunk import RrdReader

    parts: dict = {}
    for ch in RrdReader(path).stream().collect().stream():
        rb = ch.to_record_batch()
        cols = rb.schema.names
        if "time" not in cols or "Transform3D:translation" not in cols:
            continue
        t = np.asarray(rb.column("time").cast("int64").to_pylist(), float) * 1e-9
        tr = np.array([row[0] for row in rb.column("Transform3D:translation").to_pylist()], float)
        q = np.array([row[0] for row in rb.column("Transform3D:quaternion").to_pylist()], float)
        parts.setdefault(ch.entity_path, []).append((t, tr, q[:, [3, 0, 1, 2]]))
    out = {}
    for p, chunks in parts.items():
        t = np.concatenate([c[0] for c in chunks])
        order = np.argsort(t, kind="stable")
        tr, q = (np.concatenate([c[i] for c in chunks])[order] for i in (1, 2))
        out[p] = (t[order], tr, q)
    return out


def read_events(path: str) -> dict:
    """``{entity path: [(time s, text), ...]}`` of the text entries in ``path``."""
    _rerun()
    from rerun.chunk import RrdReader

    out: dict = {}
    for ch in RrdReader(path).stream().collect().stream():
        rb = ch.to_record_batch()
        if "TextLog:text" not in rb.schema.names or "time" not in rb.schema.names:
            continue
        t = np.asarray(rb.column("time").cast("int64").to_pylist(), float) * 1e-9
        texts = [row[0] if isinstance(row, list) else row for row in rb.column("TextLog:text").to_pylist()]
        out.setdefault(ch.entity_path, []).extend(zip(t.tolist(), texts))
    return {p: sorted(v) for p, v in out.items()}
