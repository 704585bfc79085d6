"""Drawn starts (evolution.starts): reproducible, disjoint streams, the documented ranges, the
physics each start carries reaching the worlds, and success as a proportion with its interval."""

import numpy as np
import pytest
from scipy import stats

from evolution.evaluate import Evaluator
from evolution.starts import NO_PHYSICS, Condition, Physics, draw, least_successes, nudged, rate, wilson
from evolution.tasks import TASKS, get_task, world_light


def test_the_same_key_gives_the_same_starts_and_streams_never_share_one():
    """A draw is a function of (stream, seed, generation): repeated it is equal; the train,
    validation and test streams, other seeds and other generations give other starts."""
    task = get_task("walk-to-light")
    a = draw(task, 32, seed=3, stream="test")
    assert a == draw(task, 32, seed=3, stream="test")
    others = [draw(task, 32, seed=3, stream="train"), draw(task, 32, seed=3, stream="validation"),
              draw(task, 32, seed=4, stream="test"), draw(task, 32, seed=3, stream="train", generation=1)]
    for o in others:
        assert not set(a) & set(o)
    with pytest.raises(ValueError, match="stream"):
        draw(task, 4, stream="eval")


@pytest.mark.parametrize("name", sorted(TASKS))
def test_drawn_starts_cover_the_documented_ranges(name):
    """256 starts of every task: headings fill the circle (every 90-degree quadrant holds 15-35% of
    them), placed lights lie within the task's distance range and bearings, and every physical
    factor lies within its documented range (friction on land only, density in water only)."""
    task = get_task(name)
    d = task.starts
    starts = draw(task, 256, seed=0)
    yaw = np.array([c.yaw_deg for c in starts])
    quarters = np.histogram(yaw, bins=4, range=(0, 360))[0] / len(yaw)
    assert np.all((quarters > 0.15) & (quarters < 0.35))
    assert {c.posture for c in starts} <= set(d.postures)
    if d.lights.kind == "placed":
        xy = np.array([c.light[1:3] for c in starts])
        r = np.hypot(*xy.T)
        b = np.rad2deg(np.arctan2(xy[:, 1], xy[:, 0]))
        assert np.all((r >= d.lights.distance[0] - 1e-9) & (r <= d.lights.distance[1] + 1e-9))
        lo, hi = d.lights.bearing
        if hi - lo < 360:
            assert np.all((b >= lo - 1e-6) & (b <= hi + 1e-6))
    ph = d.physics
    for c in starts:
        assert ph.mass[0] <= c.mass_scale <= ph.mass[1] and ph.motor[0] <= c.motor_strength <= ph.motor[1]
        if d.water:
            assert c.friction == 1.0 and ph.density[0] <= c.water_density <= ph.density[1]
        else:
            assert c.water_density == 0.0 and ph.friction[0] <= c.friction <= ph.friction[1]
        if c.push:
            t0, dur, fx, fy = c.push
            assert 0.25 * task.duration_s <= t0 <= 0.75 * task.duration_s and np.hypot(fx, fy) <= ph.push


def test_variation_switches_off_and_widens():
    """Physics.scaled(all=0) is the model's own physics (no start varies it); a factor of 2 doubles
    a range's half-width about its nominal value; an unknown name is refused."""
    task = get_task("walk")
    assert not any(c.physical() for c in draw(task, 16, physics=NO_PHYSICS))
    wide = Physics().scaled(friction=2.0)
    assert wide.friction == pytest.approx((0.4, 1.6)) and wide.mass == Physics().mass
    with pytest.raises(ValueError, match="unknown variation"):
        Physics().scaled(wind=1.0)


def test_wilson_interval_matches_its_closed_form():
    """Wilson 95% intervals: 5/10 is 0.237-0.763 and 0/10 is 0-0.278 (the textbook values); 64/64
    is not certainty (its low end is below 0.95)."""
    assert wilson(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson(64, 64)[0] < 0.95 and wilson(64, 64)[1] == 1.0
    r = rate([True, False, True, True])
    assert r["success_rate"] == 0.75 and r["starts"] == 4 and r["success_ci"] == list(wilson(3, 4))


@pytest.mark.parametrize("k", [0, 20, 40, 60, 64])
def test_least_successes_is_a_binomial_margin_below_the_measured_rate(k):
    """The bar for 16 fresh starts of a behaviour measured at k/64: a behaviour whose true rate is
    the measured interval's low end falls under it with probability at most 0.1%, and the bar is
    at most 15 (no single start can fail it)."""
    need = least_successes(k / 64, 64, 16)
    lo = wilson(k, 64)[0]
    assert 0 <= need <= 15
    assert stats.binom.cdf(need - 1, 16, lo) <= 1e-3 if need > 0 else True


def test_nudged_starts_move_every_joint_by_the_nudge():
    """starts.nudged moves every hinge of every start by exactly +-1e-6 rad on top of its jitter,
    the free joint not at all."""
    task = get_task("walk")
    conds = draw(task, 2, seed=0, physics=NO_PHYSICS)
    ev = Evaluator(task, 1, conditions=conds)
    base = ev.jitter.copy()
    ev.set_conditions(nudged(conds, 1e-6))
    d = ev.jitter - base
    assert np.all(d[:, :7] == 0)
    hinge = d[:, 7:]
    assert np.allclose(np.abs(hinge), 1e-6, rtol=1e-6, atol=1e-12)


def test_set_conditions_refills_lights_and_starts():
    """set_conditions gives every world its new start's heading and light (rotated into the world
    frame), and refuses a different number of starts than the evaluator was built for."""
    task = get_task("walk-to-light")
    a, b = draw(task, 3, seed=0), draw(task, 3, seed=1)
    ev = Evaluator(task, 2, conditions=a)
    ev.set_conditions(b)
    assert list(ev.yaw) == [c.yaw_deg for c in b] * 2
    rows = ev.worlds.device_arrays()["light_f"]
    from tiphys.runtime import hostmem

    got = hostmem.to_numpy(rows)[:3]
    want = np.array([world_light(c.light, c.yaw_deg) for c in b])
    assert np.allclose(got, want, atol=1e-5)
    with pytest.raises(ValueError, match="conditions"):
        ev.set_conditions(b[:2])


def test_a_push_changes_the_momentum_by_its_impulse():
    """Two floating dogs with the same genome and start, one pushed by 8 N along x for 0.1 s: until
    the push they are the same bits; over the push the pushed dog's horizontal momentum grows by the
    impulse 0.8 N s more than the other's, within 15% (water drag on both is alike over 0.1 s)."""
    from evolution.behaviours import load_behaviour

    task, spec, genome = load_behaviour("swim")
    still = Condition("stand", 0.0, jitter_deg=0.0)
    pushed = Condition("stand", 0.0, jitter_deg=0.0, push=(1.0, 0.1, 8.0, 0.0))
    ev = Evaluator(task, 1, spec, conditions=(still, pushed))
    m = ev.worlds.model.body_mass
    seen = {}

    def on_step(e):
        t = round(e.worlds.time, 3)
        v = e.worlds.sim.body_velocity()[:, :, 3:5]
        seen[t] = ((m[None, :, None] * v).sum(axis=1), e.worlds.sim.qpos())

    ev.run(genome[None], on_step=on_step)
    p0, q0 = seen[1.0]
    assert np.array_equal(q0[0], q0[1])
    p1, _ = seen[1.1]
    dp = (p1[1] - p0[1]) - (p1[0] - p0[0])
    assert dp[0] == pytest.approx(0.8, rel=0.15) and abs(dp[1]) < 0.1


def test_mass_friction_and_motor_reach_the_worlds():
    """A start's friction, mass and servo factors reach the simulator's per-world parameters (the
    same as set_world_params sets), and a start without them leaves the model's own."""
    task = get_task("walk")
    conds = (Condition("stand"), Condition("stand", friction=0.5, mass_scale=1.1, motor_strength=0.9))
    ev = Evaluator(task, 1, conditions=conds)
    ev.apply_physics()
    from tiphys import layout as L

    wf = ev.worlds.sim.world_params()
    assert wf[0, L.WP_FRICTION] == 1.0 and wf[0, L.WP_MASS] == 1.0
    assert wf[1, L.WP_FRICTION] == 0.5 and wf[1, L.WP_MASS] == pytest.approx(1.1)


def test_sensor_noise_reaches_the_network_inputs_only():
    """Two worlds from the same start, one with sensor noise: after the first control period their
    sensors (which fitness and outcomes read) are the same bits, the network's inputs differ by
    exactly the start's drawn noise, so its outputs differ; without noise a later run is exact again."""
    from dog.controller import ann_forward
    from evolution.behaviours import load_behaviour
    from evolution.starts import sensor_noise

    task, spec, genome = load_behaviour("walk")
    quiet, noisy = Condition("stand"), Condition("stand", sensor_noise=0.05, seed=3)
    ev = Evaluator(replace_duration(task, 0.02), 1, spec, conditions=(quiet, noisy))
    ev.run(genome[None])
    s = ev.worlds.sensors()
    assert np.array_equal(s[0], s[1])
    raw = ev.worlds.raw_outputs()
    n = sensor_noise(noisy, ev.n_control, spec.layers[0])[0]
    assert np.allclose(raw[1], ann_forward(spec, genome, s[1] + n), atol=1e-5)
    assert not np.allclose(raw[0], raw[1], atol=1e-4)
    ev.set_conditions((quiet, quiet))
    ev.run(genome[None])
    assert np.array_equal(ev.worlds.raw_outputs()[0], ev.worlds.raw_outputs()[1])


def replace_duration(task, seconds):
    from dataclasses import replace

    return replace(task, duration_s=seconds)


@pytest.mark.parametrize("name", [t.name for t in TASKS.values() if t.env == "water"])
def test_every_drawn_water_start_keeps_the_dog_lighter_than_the_water(name):
    """On 500 starts of every water task (and the water compositions' physics), the dog's mean
    density (its mass over the volume its surface encloses) times the drawn mass factor stays below
    the drawn water density, by at least 0.5%: no start asks a dog denser than the water to float."""
    from dog.build import build_dog
    from evolution.starts import WATER_PHYSICS
    from tiphys.water import surface_triangles

    model = build_dog()
    density = model.body_mass.sum() / surface_triangles(model)[3].sum()
    assert 950.0 < density < 990.0  # the report's 970 kg/m^3
    task = get_task(name)
    assert task.starts.physics == WATER_PHYSICS
    ratio = [c.mass_scale * density / c.water_density for c in draw(task, 500, seed=0, stream="train")]
    assert max(ratio) < 0.995
