"""Rerun recordings: what is read back from the .rrd file is what the simulator computed."""

from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("rerun")

from renders.rrd import read_events, read_poses, write_rrd  # noqa: E402


@pytest.fixture(scope="module")
def recording():
    from evolution.behaviours import load_behaviour
    from evolution.replay import record

    task, spec, genome = load_behaviour("stand-up")
    task = replace(task, duration_s=0.6)
    return record(task, spec, genome, task.evaluate[0])


def test_every_body_pose_reads_back_as_the_simulator_computed_it(recording, tmp_path):
    """Every moving body has one pose per control period on the time line, at the recording's
    times (within 1 ns), equal to the simulator's body_pos and body_quat to float32 rounding;
    the dog actually moves in that time (so the comparison is not of constants)."""
    path = write_rrd(recording, str(tmp_path / "r.rrd"))
    poses = read_poses(path)
    model = recording["model"]
    assert len(poses) == model.nbody - 1
    moved = 0.0
    for b in range(1, model.nbody):
        t, pos, quat = poses[f"/world/dog0/{model.body_names[b]}"]
        np.testing.assert_allclose(t, recording["t"], atol=1e-9)
        np.testing.assert_allclose(pos, recording["body_pos"][:, b], atol=1e-6)
        np.testing.assert_allclose(quat, recording["body_quat"][:, b], atol=1e-6)
        moved = max(moved, float(np.abs(pos - pos[0]).max()))
    assert moved > 0.01


def test_shapes_events_and_an_atomic_write(recording, tmp_path):
    """Each geom's shape is logged in its body's frame (a capsule's length twice its half-length),
    a composition's switches read back as timed text entries, and a folder that does not exist is
    named, leaving nothing behind."""
    from rerun.chunk import RrdReader

    events = [[(0.0, "land: stand-up"), (0.42, "land: balance")]]
    path = write_rrd(recording, str(tmp_path / "r.rrd"), events=events)
    assert read_events(path) == {"/dog0/events": [(0.0, "land: stand-up"), (pytest.approx(0.42), "land: balance")]}
    model = recording["model"]
    g = next(k for k in range(model.ngeom) if model.geom_names[k] == "lf_upper")
    want = f"/world/dog0/{model.body_names[model.geom_body[g]]}/lf_upper"
    lengths = [ch.to_record_batch().column("Capsules3D:lengths").to_pylist()[0][0]
               for ch in RrdReader(path).stream().collect().stream()
               if ch.entity_path == want and "Capsules3D:lengths" in ch.to_record_batch().schema.names]
    assert lengths == [pytest.approx(2 * model.geom_size[g][1], rel=1e-6)]
    with pytest.raises(FileNotFoundError, match="does not exist"):
        write_rrd(recording, str(tmp_path / "no" / "r.rrd"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.rrd"]
