"""The AGV (creatures/agv.py, creatures/agv_task.py): it rolls and turns as its wheels say, its
range sensors see the walls at their distances, touching a wall is judged as the footprints say,
and its starts are drawn clear of the walls, deterministically and apart by stream."""

import numpy as np
import pytest

import tiphys
from creatures import agv as V
from creatures.agv_task import clearance
from creatures.tasks import get_task
from tiphys.rotations import euler_quat, quat_to_mat


def _sim(xy, yaw_deg):
    m = V.build()
    sim = tiphys.Simulator(m, len(xy))
    q = sim.qpos()
    q[:, 0:2] = xy
    q[:, 3:7] = [euler_quat([0.0, 0.0, np.deg2rad(a)]) for a in yaw_deg]
    sim.set_qpos(q)
    sim.forward()
    return sim


def test_it_rolls_at_wheel_speed_times_radius_and_spins_about_its_axle_centre():
    """Both wheels at w: after 2 s it drives at w r (within 1%), straight (sideways under 1%); the
    wheels at +w and -w: it turns on the spot at 2 w r / track (within 5%: the caster drags and a
    wheel's two rims scrub) and its centre stays within 5 cm; reversing at full speed takes it back."""
    sim = _sim(np.array([[-1.5, -1.5], [-1.5, 1.5]]), [0.0, 0.0])
    w = 0.5 * V.WHEEL_SPEED
    sim.set_ctrl([[w, w], [w, -w]])
    sim.step(200)
    v, om = sim.body_velocity()[:, 1, 3:], sim.body_velocity()[:, 1, 2]
    assert v[0, 0] == pytest.approx(w * V.WHEEL_R, rel=0.01) and abs(v[0, 1]) < 0.01 * w * V.WHEEL_R
    assert om[1] == pytest.approx(-2 * w * V.WHEEL_R / (2 * V.WHEEL_Y), rel=0.05)
    assert np.linalg.norm(sim.body_pos()[1, 1, :2] - [-1.5 + V.WHEEL_X, 1.5]) < 0.05 + V.WHEEL_X
    sim.set_ctrl([[-V.WHEEL_SPEED, -V.WHEEL_SPEED], [0, 0]])
    sim.step(200)
    assert sim.body_velocity()[0, 1, 3] == pytest.approx(-V.WHEEL_SPEED * V.WHEEL_R, rel=0.01)


def test_range_sensors_see_the_walls_at_their_distances():
    """Facing +x at (0.4, 1.5): the middle ray reads the distance from its origin to the east wall,
    the left one (90 degrees) and the 60-degree one to the north wall, the right one to the pillar's
    top face (to 1e-4 m); turned to face -x, the middle ray finds nothing within its 2 m cutoff and
    reads the cutoff."""
    sim = _sim(np.array([[0.4, 1.5], [0.4, 1.5]]), [0.0, 180.0])
    r = sim.ranges()
    k = {a: i for i, a in enumerate(np.rad2deg(V.RAY_ANGLES).round().astype(int))}
    s60 = np.sin(np.deg2rad(60))
    assert r[0, k[0]] == pytest.approx(V.ROOM - 0.4 - V.CHASSIS[0], abs=1e-4)
    assert r[0, k[90]] == pytest.approx(V.ROOM - 1.5 - V.CHASSIS[1], abs=1e-4)
    assert r[0, k[60]] == pytest.approx((V.ROOM - 1.5 - V.CHASSIS[1] * s60) / s60, abs=1e-4)
    assert r[0, k[-90]] == pytest.approx(1.5 - V.CHASSIS[1] - V.PILLAR, abs=1e-4)
    assert r[1, k[0]] == pytest.approx(V.RANGE)  # 2.5 + 0.4 - 0.2 m to the west wall


def test_touching_is_the_footprints_overlapping():
    """The chassis' front 5 mm from the east wall touches (1 cm margin), 3 cm from it does not; a
    chassis turned 45 degrees beside the pillar touches it when the pillar's corner pokes its side
    (none of its own corners inside the pillar), and not 3 cm farther off."""
    R0, Rd = np.eye(3), quat_to_mat(euler_quat([0, 0, -np.pi / 4]))  # Rd: its y along the diagonal (1, 1)
    east = V.ROOM - V.CHASSIS[0]
    pos = np.array([[east - 0.005, 0, 0], [east - 0.03, 0, 0]])
    assert V.touching(pos, np.stack([R0, R0])).tolist() == [True, False]
    # the chassis' right side 5 mm (then 35 mm) out from the pillar's corner (0.5, 0.5), square to the diagonal
    side = np.array([[0.5 + (V.CHASSIS[1] + gap) / np.sqrt(2)] * 2 + [0.0] for gap in (0.005, 0.035)])
    Rs = np.stack([Rd, Rd])
    corners = V.footprint(side, Rs)
    inside = (np.abs(corners) < V.PILLAR).all(-1)
    assert not inside.any()
    assert V.touching(side, Rs).tolist() == [True, False]


def test_starts_are_clear_of_the_walls_deterministic_and_apart_by_stream():
    """500 drawn starts and goals lie at least 0.45 m from every wall, goals 1.5-3.5 m from their
    start, limits in 0.25-0.5 m/s; the same seed and stream draw the same starts; no test start is
    a train or validation one."""
    task = get_task("agv-to-goal")
    s = task.draw(500, 0, "train", generation=3)
    assert clearance(s.xy).min() >= 0.45 and clearance(s.goal).min() >= 0.45
    dist = np.linalg.norm(s.goal - s.xy, axis=1)
    assert dist.min() >= 1.5 and dist.max() <= 3.5
    assert s.limit.min() >= 0.25 and s.limit.max() <= 0.5
    assert np.array_equal(task.draw(500, 0, "train", generation=3).xy, s.xy)
    xy = {st: task.draw(16, 0, st).xy for st in ("train", "validation", "test")}
    assert not np.isclose(xy["test"][:, None], xy["train"][None]).all(-1).any()
    assert not np.isclose(xy["test"][:, None], xy["validation"][None]).all(-1).any()


def test_inputs_give_the_goal_direction_and_outputs_scale_with_the_limit():
    """At (1, -1.5) facing +y, a goal at (1, 0.5) is straight ahead, 2 m away: direction (1, 0),
    distance 2/3; the speed inputs are in units of the limit; full outputs drive the rims at the
    limit (wheel speed limit / r), and with both wheels so it drives at the limit within 1%."""
    sim = _sim(np.array([[1.0, -1.5]]), [90.0])
    limit = np.array([0.3])
    x = V.observe(sim, np.array([[1.0, 0.5]]), limit)[0]
    assert x.shape == (V.N_INPUTS,) and x[:3] == pytest.approx([1.0, 0.0, 2.0 / 3.0], abs=1e-6)
    w = V.wheel_speeds(np.array([[1.0, 1.0]]), limit)
    assert w == pytest.approx(np.array([[0.3 / V.WHEEL_R] * 2]))
    sim.set_ctrl(w)
    sim.step(300)
    x = V.observe(sim, np.array([[1.0, 0.5]]), limit)[0]
    assert x[3] == pytest.approx(1.0, rel=0.01) and abs(x[4]) < 0.01
