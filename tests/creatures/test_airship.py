"""The airship (creatures/airship.py) and the creatures' evolution (creatures/run.py): its physics
as designed, its sensors, deterministic episodes and draws, and a run that resumes bit for bit."""

import json

import numpy as np
import pytest

import tiphys
from creatures import airship as A
from creatures.run import Recipe, evolve, measure
from creatures.shipped import names as shipped_names
from creatures.tasks import Episodes, get_task
from tiphys.rotations import euler_quat


def _sim(n=1):
    m = A.build()
    return m, tiphys.Simulator(m, n, water=A.medium())


def _displaced(m):
    from tiphys.water import surface_triangles

    return surface_triangles(m)[3][1]  # the body's enclosed volume


def test_it_is_a_little_heavier_than_the_air_it_displaces_and_the_lift_rotor_holds_it():
    """Its mass is HEAVY times that of the air its envelope, gondola and fins displace: released at
    rest it sinks at first at g (rho V - m) / m (within 2% over 0.1 s);
    with the lift rotor at sqrt((m - rho V) g / LIFT) it stays within 1 mm over 2 s."""
    m, sim = _sim(2)
    V, mass = _displaced(m), m.body_mass[1]
    net = (A.AIR * V - mass) * 9.81  # N, negative: it sinks
    assert mass == pytest.approx(A.HEAVY * A.AIR * V, rel=1e-6)
    hover = np.sqrt(-net / A.LIFT)
    sim.set_ctrl([[0, 0, 0], [0, 0, hover]])
    sim.step(20)
    dz = sim.body_pos()[:, 1, 2] - 2.0
    assert dz[0] == pytest.approx(0.5 * net / mass * 0.1 * 0.105, rel=0.02)  # a t (t + h) / 2
    sim.step(380)
    assert abs(sim.body_pos()[1, 1, 2] - 2.0) < 1e-3


def test_it_rights_itself_and_the_side_rotors_push_and_turn_it():
    """Tilted 20 degrees it swings about upright (centre of mass below the centre of buoyancy, a
    period of about 1.5 s) and the swing dies down: at most half the start's over 25-30 s (measured
    7.8 degrees); both side rotors forward move it along its heading; left forward and right back
    turn it clockwise seen from above."""
    m, sim = _sim(3)
    q = sim.qpos()
    q[0, 3:7] = euler_quat(np.deg2rad([20.0, 0, 0]))
    q[1:, 3:7] = euler_quat(np.deg2rad([0, 0, 90.0]))
    sim.set_qpos(q)
    hover = np.sqrt((m.body_mass[1] - A.AIR * _displaced(m)) * 9.81 / A.LIFT)
    sim.set_ctrl([[0, 0, hover], [1, 1, hover], [1, -1, hover]])
    tilt = []
    for k in range(300):
        sim.step(20)
        tilt.append(np.rad2deg(np.arccos(np.clip(sim.body_xmat()[0, 1, 2, 2], -1, 1))))
        if k == 99:  # 10 s
            p, w = sim.body_pos()[:, 1], sim.body_velocity()[:, 1, :3]
    assert max(tilt[:50]) > 15.0 and min(tilt[:50]) < 2.0  # it swings through upright
    assert max(tilt[250:]) < 10.0
    assert p[1, 1] > 3.0 and abs(p[1, 0]) < 0.3 * p[1, 1]  # heading +y: it went along y
    assert w[2, 2] < -0.05


def test_sensors_give_the_goal_and_velocity_in_the_body_frame():
    """Facing +y (yaw 90 degrees), a goal 2 m along world +x reads (0, -2, 0) / 3 in the body frame
    (x forward, y left), and a far goal is clipped to 3 m; at rest the velocity inputs are zero and
    the tilt inputs too."""
    m, sim = _sim(2)
    q = sim.qpos()
    q[:, 3:7] = euler_quat(np.deg2rad([0, 0, 90.0]))
    sim.set_qpos(q)
    sim.forward()
    goal = np.array([[2.0, 0.0, 2.0], [0.0, 30.0, 2.0]])
    x = A.observe(sim, goal)
    np.testing.assert_allclose(x[0, :3], [0.0, -2.0 / 3.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(x[1, :3], [1.0, 0.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(x[:, 3:], 0.0, atol=1e-6)


def test_episodes_and_draws_are_deterministic_and_streams_disjoint():
    """The same genomes on the same starts give the same fitness bit for bit; a start drawn from the
    test stream is never one of the train or validation stream's with the same seed."""
    task = get_task("airship-to-goal")
    ep = Episodes(task)
    g = np.random.default_rng(1).normal(0, 0.3, (3, task.policy().genome_length))
    s = task.draw(2, 0, "train", generation=0)
    assert np.array_equal(ep.fitness(g, s), ep.fitness(g, s))
    goals = {st: task.draw(8, 0, st).goal for st in ("train", "validation", "test")}
    assert not np.isclose(goals["test"][:, None], goals["train"][None]).all(-1).any()
    assert not np.isclose(goals["test"][:, None], goals["validation"][None]).all(-1).any()


def test_a_killed_run_resumes_bit_for_bit(tmp_path):
    """Two generations in one go, or one then a resume for the second, give the same log, the same
    chosen genome and the same measured outcomes; a finished directory is not overwritten."""
    tiny = Recipe(population=4, generations=2, train_starts=1, validation_starts=2, candidates=1)
    a, b = tmp_path / "a", tmp_path / "b"
    evolve("airship-to-goal", str(a), seed=3, recipe=tiny)
    evolve("airship-to-goal", str(b), seed=3, recipe=Recipe(**{**tiny.__dict__, "generations": 1}))
    cfg = json.loads((b / "config.json").read_text())
    cfg["generations"] = 2
    (b / "config.json").write_text(json.dumps(cfg, indent=1) + "\n")  # as if it had been started for 2
    evolve("airship-to-goal", str(b), seed=3, recipe=tiny, resume=True)
    assert (a / "log.jsonl").read_text().splitlines()[1].split('"wall_s"')[0] == \
        (b / "log.jsonl").read_text().splitlines()[1].split('"wall_s"')[0]
    ga, gb = np.load(a / "best.npz")["genome"], np.load(b / "best.npz")["genome"]
    assert np.array_equal(ga, gb)
    assert measure(str(a), 2)["outcomes"] == measure(str(b), 2)["outcomes"]
    with pytest.raises(ValueError, match="already holds a run"):
        evolve("airship-to-goal", str(a), seed=3, recipe=tiny)


@pytest.mark.parametrize("name", shipped_names())
def test_each_shipped_creature_clears_its_measured_rate_on_other_starts(name):
    """A shipped creature behaviour on 16 other held-out starts (seed 1; its rate was measured on 64
    of seed 0) succeeds at least as often as a behaviour at its measured rate should: the 0.1%
    quantile of Binomial(16, p), p the lower end of the measured rate's Wilson interval; the
    airship's measured rate is at least 90% on 64 starts."""
    from creatures.shipped import manifest
    from evolution.starts import least_successes

    rec = manifest()[name]["measured"]["nominal"]
    assert rec["starts"] == 64 and rec["seed"] == 0 and rec["stream"] == "test"
    assert name != "airship-to-goal" or rec["success_rate"] >= 0.9
    r = measure(name, 16, seed=1)
    assert r["successes"] >= least_successes(rec["success_rate"], rec["starts"], 16)
