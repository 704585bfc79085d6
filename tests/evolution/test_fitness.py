"""The report's fitness formulas against hand-computed values."""

import numpy as np
import pytest

from evolution import fitness as F


def test_f1_term_and_stood():
    """F1 summand: a torso 0.2 m high and level gives 200 + 1 + 1 = 202; stood needs > 140 mm and
    sin x + sin z > 1.8 (eqs. 8, 9)."""
    assert F.f1_term(0.2, 1.0, 1.0) == pytest.approx(202.0)
    assert F.f1_term(0.05, 0.0, 0.9) == pytest.approx(50.9)
    assert F.stood(0.15, 0.95, 0.9) and not F.stood(0.13, 1.0, 1.0) and not F.stood(0.2, 0.9, 0.85)
    assert F.f1_term(0.2, 1.0, 1.0, tilt_weight=100.0) == pytest.approx(400.0)  # the documented shaping option


def test_f2_term_with_fall_penalty():
    """F2 summand: 1.5 m from the light, facing it, upright: 150 - 10 = 140; facing away: 160; fallen
    (sin x + sin z < 1) adds the penalty of 100."""
    assert F.f2_term(1.5, 0.0, 1.0, 1.0) == pytest.approx(140.0)
    assert F.f2_term(1.5, np.pi, 1.0, 1.0) == pytest.approx(160.0)
    assert F.f2_term(1.5, 0.0, 0.2, 0.5) == pytest.approx(240.0)


def test_f3_term():
    """F3 summand: 0.8 m away, bearing 60 degrees, pitch 0, roll 90 degrees:
    80 - 30 * 0.5 - 15 * 1 - 15 * 0 = 50."""
    assert F.f3_term(0.8, np.deg2rad(60), 0.0, np.pi / 2) == pytest.approx(50.0)
    assert F.f3_term(0.8, np.deg2rad(60), 0.0, np.pi / 2, head_under=True, head_penalty=100.0) == pytest.approx(150.0)


def test_f3_head_penalty_on_the_device_counts_the_steps_under_water():
    """The device's F3 with the head-under-water penalty differs from the report's F3 by exactly the
    penalty times the number of control periods the head was under (1 - afloat of the steps)."""
    from dataclasses import replace

    from dog.controller import ControllerSpec, neutral_genome
    from evolution.evaluate import Evaluator
    from evolution.tasks import get_task

    task = replace(get_task("swim"), duration_s=2.0)
    spec = ControllerSpec(hidden=(4,))
    g = neutral_genome(spec)[None]
    plain = Evaluator(task, 1, spec, f3_head_penalty=0.0).outcomes(g)
    shaped = Evaluator(task, 1, spec, f3_head_penalty=100.0).outcomes(g)
    for a, b in zip(plain, shaped):
        under = round((1 - a["afloat"]) * 100)  # 100 control periods in 2 s
        assert 0 < under < 100
        assert b["fitness"] - a["fitness"] == pytest.approx(100.0 * under, rel=1e-5)


def _neutral(task_name, starts=None, duration_s=1.0):
    """(task, spec, genomes): the neutral genome (hidden (4,)) on ``task_name`` cut to ``duration_s``,
    trained on ``starts`` (default: standing, and standing turned 90 degrees with jitter)."""
    from dataclasses import replace

    from dog.controller import ControllerSpec, neutral_genome
    from evolution.tasks import Condition, get_task

    starts = starts or (Condition("stand"), Condition("stand", 90.0, jitter_deg=3.0))
    spec = ControllerSpec(hidden=(4,))
    return replace(get_task(task_name), duration_s=duration_s, train=starts), spec, neutral_genome(spec)[None]


def _run(task, spec, g, per_step=None, **options):
    """(fitness per start, the sum over control periods of ``per_step(ev)``) of one Evaluator run."""
    from evolution.evaluate import Evaluator

    total = [0.0]

    def add(ev):
        total[0] = total[0] + per_step(ev)

    fit = Evaluator(task, 1, spec, **options).run(g, on_step=add if per_step else None)[:, 0]
    return fit, np.asarray(total[0])


def _stood(ev):
    from evolution.kernels import A_STOOD

    return ev.acc.to_numpy()[:, A_STOOD]


def test_f1_stood_bonus_on_the_device_counts_the_steps_stood():
    """The device's F1 with the stood bonus differs from the report's F1 by exactly the bonus times
    the number of control periods in which eqs. 8 and 9 held (minimisation form: lower is better),
    and the reference f1_term adds the bonus only when stood."""
    assert F.f1_term(0.2, 1.0, 1.0, stood_bonus=50.0) == pytest.approx(252.0)
    assert F.f1_term(0.1, 1.0, 1.0, stood_bonus=50.0) == pytest.approx(102.0)
    task, spec, g = _neutral("stand-up")
    plain, stood_steps = _run(task, spec, g, _stood)
    shaped, _ = _run(task, spec, g, f1_stood_bonus=50.0)
    assert np.all(stood_steps > 25)  # of 50 control periods: the neutral genome keeps standing
    assert shaped - plain == pytest.approx(-50.0 * stood_steps, rel=1e-5)

    def weigh(ev):  # with the ramp, each stood step weighs 2 t / T (t at the period's start)
        return _stood(ev) * 2.0 * (ev.worlds.time - task.control_dt) / task.duration_s

    _, stood_t = _run(task, spec, g, weigh)
    ramped, _ = _run(task, spec, g, f1_stood_bonus=50.0, f1_stood_ramp=True)
    assert ramped - plain == pytest.approx(-50.0 * stood_t, rel=1e-4)


def test_f2_stood_bonus_counts_the_steps_stood_and_only_for_f2():
    """F2 with a composition's stood bonus is the report's F2 minus the bonus per control period in
    which eqs. 8 and 9 held (the trajectory is the same); F1's bonus leaves F2 alone, and F2's
    leaves F1 alone."""
    task, spec, g = _neutral("walk-to-light")
    plain, counts = _run(task, spec, g, _stood)
    assert np.all(counts > 25)
    shaped, _ = _run(task, spec, g, f2_stood_bonus=80.0)
    assert shaped - plain == pytest.approx(-80.0 * counts, rel=1e-5)
    assert np.array_equal(_run(task, spec, g, f1_stood_bonus=80.0)[0], plain)
    f1, _, _ = _neutral("stand-up", duration_s=0.4)
    assert np.array_equal(_run(f1, spec, g, f2_stood_bonus=80.0)[0], _run(f1, spec, g)[0])


def test_f1_calm_spin_counts_only_the_steps_stood_still():
    """With ``f1_calm_spin`` S, F1's stood bonus counts only the control periods in which eqs. 8-9
    held and the torso turned slower than S rad/s: the difference to the report's F1 is the bonus
    times exactly those periods; S = 0 is the ungated bonus."""
    from evolution.evaluate import Evaluator
    from evolution.tasks import Condition

    task, spec, g = _neutral("stand-up", (Condition("stand", jitter_deg=3.0, seed=1),
                                          Condition("lean-right", 90.0, jitter_deg=3.0)))

    def stood_and_calm(ev):
        st = _stood(ev)
        return np.stack([st, st * (np.linalg.norm(ev.worlds.sim.qvel()[:, 3:6], axis=1) < 0.5)])

    plain, (stood, calm) = _run(task, spec, g, stood_and_calm)
    assert 0 < calm[0] < stood[0]  # standing: some stood periods are calm, some are not
    gated, _ = _run(task, spec, g, f1_stood_bonus=50.0, f1_calm_spin=0.5)
    assert gated - plain == pytest.approx(-50.0 * calm, rel=1e-5)
    ungated, _ = _run(task, spec, g, f1_stood_bonus=50.0)
    assert ungated - plain == pytest.approx(-50.0 * stood, rel=1e-5)
    # stood_fraction: of the periods since first standing, those stood (None: it never stood)
    out = Evaluator(task, 1, spec).outcomes(g)
    assert out[0]["time_to_stand_s"] == 0.0 and out[0]["stood_fraction"] == pytest.approx(stood[0] / 50)
    assert stood[1] == 0 and out[1]["stood_fraction"] is None


def test_f1_bonus_thresholds_count_only_the_steps_stood_by_them():
    """With ``f1_bonus_tilt`` T and ``f1_bonus_height`` H, F1's stood bonus counts only the control
    periods in which the tilt sum exceeded T and the torso H (from the sensors the period's terms are
    computed from): the difference to the report's F1 is the bonus times exactly those periods; at
    eqs. 8-9's own thresholds (1.8, 0.14 m) it is the default bonus, bit for bit."""
    from dog.controller import IN_HEIGHT, IN_TILT
    from evolution.tasks import Condition

    task, spec, g = _neutral("stand-up", (Condition("stand", jitter_deg=3.0, seed=1),
                                          Condition("lean-right", 90.0, jitter_deg=3.0)))

    def counts(ev):
        s = ev.worlds.device_arrays()["sens"].to_numpy()
        h, tilt = 0.3 * s[:, IN_HEIGHT], s[:, IN_TILT] + s[:, IN_TILT + 1]
        return np.stack([_stood(ev), (h > 0.14) & (tilt > 1.8), (h > 0.222) & (tilt > 1.998)])

    plain, (stood, eqs, strict) = _run(task, spec, g, counts)
    assert np.array_equal(stood, eqs)  # the sensors read here are the ones the kernel used
    assert 0 < strict[0] < stood[0]  # the neutral stance meets the stricter thresholds some of the time
    shaped, _ = _run(task, spec, g, f1_stood_bonus=50.0, f1_bonus_tilt=1.998, f1_bonus_height=0.222)
    assert shaped - plain == pytest.approx(-50.0 * strict, rel=1e-5)
    default, _ = _run(task, spec, g, f1_stood_bonus=50.0)
    assert np.array_equal(_run(task, spec, g, f1_stood_bonus=50.0, f1_bonus_tilt=1.8, f1_bonus_height=0.14)[0],
                          default)


def test_f1_bonus_posture_weighs_each_stood_step_by_the_outputs_distance_from_the_neutral_posture():
    """With ``f1_bonus_posture`` p, each stood period's bonus is times 1 - p * m, m the mean square of
    the network's 14 target outputs' distances from the neutral posture's raw outputs (each over its
    farthest): the difference to the report's F1 is exactly that sum; the neutral genome (m = 0)
    earns the whole bonus."""
    from dog.controller import N_OUT, NEUTRAL_ABD_RAW, OUT_ABD, OUT_TORSO

    task, spec, g = _neutral("stand-up")
    plain, stood = _run(task, spec, g, _stood)
    assert np.all(stood > 25)
    neutral, _ = _run(task, spec, g, f1_stood_bonus=50.0, f1_bonus_posture=1.0)
    assert neutral - plain == pytest.approx(-50.0 * stood, rel=1e-5)  # float32 reals
    bent = g + 0.6 * np.random.default_rng(3).standard_normal(g.shape)
    ref = np.zeros(N_OUT)
    ref[OUT_ABD:OUT_ABD + 4] = NEUTRAL_ABD_RAW * np.array([1.0, -1.0, 1.0, -1.0])

    def weighed(ev):
        raw = ev.worlds.raw_outputs()[:, OUT_TORSO:]
        m = np.mean(((raw - ref[OUT_TORSO:]) / (1.0 + np.abs(ref[OUT_TORSO:]))) ** 2, axis=1)
        return np.stack([_stood(ev), _stood(ev) * (1.0 - 0.5 * m)])

    plain, (stood, earned) = _run(task, spec, bent, weighed)
    assert np.all(stood > 0) and np.all(earned < stood - 1.0)  # bent outputs earn visibly less
    shaped, _ = _run(task, spec, bent, f1_stood_bonus=50.0, f1_bonus_posture=0.5)
    assert shaped - plain == pytest.approx(-50.0 * earned, rel=1e-5)
