"""Composition: rules choose behaviours on the device, switches copy genomes and blend the servo
targets, and composition files are checked with one-line errors."""

import numpy as np
import pytest

from dog.controller import OUT_MU, OUT_OFFSET, ControllerSpec, neutral_genome
from evolution.composition.compose import Composer, CompositionError, load_composition

SPEC = ControllerSpec(hidden=(4,))


def _behaviour(path, task, genome):
    np.savez(path, genome=genome, task=task, hidden=np.asarray(SPEC.hidden))
    return str(path)


def _comp(tmp_path, blend, extra=""):
    calm = neutral_genome(SPEC)
    bold = calm.copy()
    bias = bold[-20:]  # the output biases (a view)
    bias[OUT_MU:OUT_MU + 4] = 2.0  # big strides
    bias[OUT_OFFSET:OUT_OFFSET + 4] = [0.8, 0.8, -0.8, -0.8]
    _behaviour(tmp_path / "calm.npz", "walk", calm)
    _behaviour(tmp_path / "bold.npz", "walk-to-light", bold)
    p = tmp_path / f"c{blend}.toml"
    p.write_text(f"""
name = "t"
env = "land"
duration_s = 1.2
default = "calm"
dwell_s = 0.2
blend_s = {blend}
criteria = {{ no_fall = true }}
{extra}
[behaviours]
calm = "calm.npz"
bold = "bold.npz"

[[rule]]
use = "bold"
when = ["time > 0.5"]

[[condition]]
light = [2.0, 0.0]

[[condition]]
yaw_deg = 90.0
light = [0.0, 2.0]
""")
    return load_composition(str(p))


def _run(comp):
    c = Composer(comp)
    ctrl = []
    c.run(on_step=lambda ev: ctrl.append(ev.worlds.sim.ctrl()))
    return c, np.array(ctrl), np.array(c.history)


def test_rules_switch_behaviours_at_the_stated_condition(tmp_path):
    """'time > 0.5' hands every world from the default to the rule's behaviour at the first control
    period after 0.5 s (t = 0.52 s), and that world's genome is then the new behaviour's."""
    c, _, hist = _run(_comp(tmp_path, 0.3))
    t = np.arange(len(hist)) * 0.02
    switch = np.argmax(hist[:, 0] == 1)
    assert np.all(hist[t < 0.5 - 1e-9] == 0) and t[switch] == pytest.approx(0.52) and np.all(hist[switch:] == 1)
    g = c.ev.worlds.device_arrays()["genome"].to_numpy()
    assert np.allclose(g, np.load(tmp_path / "bold.npz")["genome"], atol=1e-6)


def test_blending_makes_the_hand_over_smooth(tmp_path):
    """Without blending the servo targets jump at the switch; with a 0.3 s blend the largest change
    between control periods around the switch is at most a third of that jump."""
    _, hard, _ = _run(_comp(tmp_path, 0.0))
    _, soft, _ = _run(_comp(tmp_path, 0.3))
    k = 26  # the control period of the switch
    jump_hard = np.abs(np.diff(hard[k - 2:k + 3], axis=0)).max()
    jump_soft = np.abs(np.diff(soft[k - 2:k + 3], axis=0)).max()
    assert jump_hard > 0.3 and jump_soft < jump_hard / 3


def test_the_first_behaviour_runs_as_it_was_evolved(tmp_path):
    """Until the first switch a composition is its default behaviour alone: the servo targets of
    every control period equal those of the behaviour's own evaluation, though blend_s > 0 (there is
    nothing to blend from: blending in from the start posture turned swim-left into a right turn)."""
    from evolution.evaluate import Evaluator
    from evolution.tasks import get_task

    c, ctrl, hist = _run(_comp(tmp_path, 0.3))
    ev = Evaluator(get_task("walk"), 1, SPEC, conditions=c.conditions)
    alone = []
    ev.run(neutral_genome(SPEC)[None], on_step=lambda e: alone.append(e.worlds.sim.ctrl()))
    first = int(np.argmax(hist[:, 0] != hist[0, 0]))  # the control period of the first switch
    assert first > 10
    assert np.array_equal(ctrl[:first], np.array(alone)[:first])


def test_enter_clauses_are_needed_to_take_over_but_not_to_stay(tmp_path):
    """A rule with when = time < 1.0 and enter = 0.5 < time < 0.6 takes over at the first control
    period after 0.5 s and keeps its behaviour until 1.0 s, long after its enter clauses stopped
    holding; then the default takes over again."""
    _comp(tmp_path, 0.3)
    p = tmp_path / "c0.3.toml"
    rule = 'when = ["time < 1.0"]\nenter = ["time > 0.5", "time < 0.6"]'
    p.write_text(p.read_text().replace('when = ["time > 0.5"]', rule))
    comp = load_composition(str(p))
    assert comp.rules[0].enter == (("time", ">", 0.5), ("time", "<", 0.6))
    _, _, hist = _run(comp)
    t = np.arange(len(hist)) * 0.02
    bold = t[hist[:, 0] == 1]
    assert bold[0] == pytest.approx(0.52) and bold[-1] == pytest.approx(0.98) and len(bold) == 24


def test_must_stand_and_stood_bonus(tmp_path):
    """``must_stand``: a dog that reaches the light without ever standing (eqs. 8 and 9) fails;
    ``min_stood_fraction``: nor one that stood less than that fraction of the time since; a
    composition's ``stood_bonus`` is the F2 shaping its Evaluator gets (0: the report's F2)."""
    from evolution.tasks import Task

    t = Task("t", "", "land", "F2", 1.0, (), (), criteria={"max_final_distance": 0.5, "must_stand": True})
    crawled = {"final_distance": 0.3, "time_to_stand_s": None, "stood": False, "stood_fraction": None}
    assert not t.success(crawled) and t.success({**crawled, "time_to_stand_s": 2.5})
    upright = Task("t", "", "land", "F2", 1.0, (), (), criteria={"min_stood_fraction": 0.5})
    assert not upright.success(crawled) and not upright.success({**crawled, "stood_fraction": 0.4})
    assert upright.success({**crawled, "stood_fraction": 0.5})
    assert Composer(_comp(tmp_path, 0.3)).ev.f2_stood_bonus == 0.0
    assert Composer(_comp(tmp_path, 0.3, "stood_bonus = 200.0")).ev.f2_stood_bonus == 200.0


def test_a_land_composition_may_be_scored_by_f1(tmp_path):
    """``fitness = "F1"`` (a sequence that ends standing): one behaviour in both slots, unblended, the
    composition scores exactly what the Evaluator gives that behaviour alone on the same starts under
    F1 with the stand tasks' tilt weight, the file's stood bonus and calm spin; under F2 the same
    run scores otherwise (distance to the light, not height); the file's bonus thresholds and
    posture weight reach the evaluator."""
    from dataclasses import replace

    from evolution.evaluate import Evaluator

    f1 = _comp(tmp_path, 0.0, 'fitness = "F1"\nstood_bonus = 300.0\ncalm_spin = 1.0')
    calm = str(tmp_path / "calm.npz")
    f1 = replace(f1, behaviours=(("calm", calm), ("bold", calm)))
    task = f1.task()
    assert task.fitness == "F1" and task.f1_tilt_weight == 100.0
    alone = Evaluator(task, 1, SPEC, conditions=f1.conditions, f1_stood_bonus=300.0, f1_calm_spin=1.0)
    want = alone.evaluate(np.load(calm)["genome"][None])[0]
    got = Composer(f1, candidates=1, evolving="bold").fitness(np.load(calm)["genome"][None])[0]
    assert np.isfinite(want) and got == pytest.approx(want, rel=1e-6)
    f2 = Composer(replace(f1, fitness="F2", calm_spin=0.0), candidates=1, evolving="bold")
    assert abs(f2.fitness(np.load(calm)["genome"][None])[0] - got) > 100.0
    strict = _comp(tmp_path, 0.0, 'fitness = "F1"\nstood_bonus = 300.0\nbonus_tilt = 1.9\nbonus_height = 0.17\n'
                                  'bonus_posture = 0.5')
    ev = Composer(strict).ev
    assert (ev.f1_bonus_tilt, ev.f1_bonus_height_mm, ev.f1_bonus_posture) == pytest.approx((1.9, 170.0, 0.5))


def test_success_bonus_is_taken_off_each_start_that_succeeds(tmp_path):
    """``success_bonus`` B: a tuning's fitness (minimised) is the plain one minus B times the share
    of its starts that meet the criteria, so that candidates rank by successes first; a stage's own
    value is read from the file's [tuned] recipe."""
    from dataclasses import replace

    comp = _comp(tmp_path, 0.3)
    g = np.load(tmp_path / "bold.npz")["genome"][None]
    plain = Composer(comp, candidates=1, evolving="bold")
    ok = np.mean([o["success"] for o in plain.run(candidates=g)])
    f0 = plain.fitness(g)[0]
    f1 = Composer(replace(comp, success_bonus=1000.0), candidates=1, evolving="bold").fitness(g)[0]
    assert 0.0 < ok and f1 == pytest.approx(f0 - 1000.0 * ok, rel=1e-6)
    p = tmp_path / "c0.3.toml"
    p.write_text(p.read_text() + '\n[tuned.bold]\nfrom = "bold.npz"\nsuccess_bonus = 50.0\n'
                 'then = [{ generations = 2, success_bonus = 80.0 }]\n')
    stages = load_composition(str(p)).tuned[0].stages()
    assert [st.success_bonus for st in stages] == [50.0, 80.0]


def test_spin_is_the_torso_angular_speed(tmp_path):
    """A rule on ``spin`` takes over at the first control period whose start has the torso turning
    faster than the threshold (|qvel[3:6]| of the free joint, rad/s), not before."""
    _comp(tmp_path, 0.0)
    p = tmp_path / "c0.0.toml"
    p.write_text(p.read_text().replace('when = ["time > 0.5"]', 'when = ["spin > 0.4"]')
                 .replace("duration_s = 1.2", 'duration_s = 1.2\nposture = "lean-right"'))
    c = Composer(load_composition(str(p)))
    spin = [np.linalg.norm(c.ev.worlds.sim.qvel()[:, 3:6], axis=1)]
    c.run(on_step=lambda ev: spin.append(np.linalg.norm(ev.worlds.sim.qvel()[:, 3:6], axis=1)))
    hist = np.array(c.history)
    for w in range(hist.shape[1]):
        fast = np.nonzero(np.array(spin)[:len(hist), w] > 0.4)[0]
        assert len(fast) > 0
        assert np.all(hist[:fast[0], w] == 0) and hist[fast[0], w] == 1


def test_a_condition_light_may_move_on_a_line(tmp_path):
    """light_velocity makes the condition's light a line light: in the world frame it starts at the
    light's position rotated by the heading and moves with the velocity rotated the same way."""
    from dog import light as L
    from evolution.tasks import world_light

    comp = _comp(tmp_path, 0.3)
    p = tmp_path / "c0.3.toml"
    p.write_text(p.read_text().replace("yaw_deg = 90.0\nlight = [0.0, 2.0]",
                                       "yaw_deg = 90.0\nlight = [0.0, 2.0]\nlight_velocity = [0.1, 0.0]"))
    moving = load_composition(str(p)).conditions[1]
    assert comp.conditions[1].light[0] == L.FIXED and moving.light[0] == L.LINE
    w = world_light(moving.light, moving.yaw_deg)
    assert L.position(w, 10.0)[:2] == pytest.approx([-2.0, 1.0], abs=1e-12)


@pytest.mark.parametrize("bad, message", [
    ("colour = 3", "unknown key"),
    ("tuned = 3", "'tuned' must be a table"),
    ("[[rule]]\nuse = \"bold\"\nwhen = [\"speed > 1\"]", "cannot read clause 'speed > 1'"),
    ("[[rule]]\nuse = \"nobody\"", "rule 2 uses 'nobody'"),
    ("[[rule]]\nuse = \"bold\"\nuntil = [\"time > 1\"]", "rule 2: unknown key"),
    ("criteria = { no_fal = true }", "criteria \\['no_fal'\\]: known criteria"),
    ("stood_bonus = -1.0", "stood_bonus must be a number >= 0"),
    ("success_bonus = -1.0", "success_bonus must be a number >= 0"),
    ("fitness = \"F3\"", "fitness = 'F3': on land"),
    ("calm_spin = 1.0", "calm_spin = 1.0: a number >= 0 \\(rad/s\\), with fitness"),
    ("bonus_tilt = 1.9", "bonus_tilt = 1.9: the F1 bonus's threshold, 0-2 .*with fitness"),
    ("fitness = \"F1\"\nbonus_height = 0.7", "bonus_height = 0.7: the F1 bonus's threshold, 0-0.5 m"),
    ("fitness = \"F1\"\nbonus_posture = 1.5", "bonus_posture = 1.5: the F1 bonus's posture weight, 0-1"),
    ("bonus_posture = 0.5", "bonus_posture = 0.5: the F1 bonus's posture weight.*with fitness"),
    ("[tuned.bold]\nfrom = \"bold.npz\"\noptimizer = \"pso\"", "optimizer = 'pso'"),
    ("[[condition]]\nlight = [1.0, 0.0]\nspeed = 2", "condition 1: unknown key"),
    ("[[condition]]\nlight_velocity = [0.1]", "condition 1: light_velocity must be"),
])
def test_bad_composition_files_are_one_line_errors(tmp_path, bad, message):
    """A malformed composition names the file and the problem."""
    good = _comp(tmp_path, 0.3)
    assert good.name == "t"
    p = tmp_path / "c0.3.toml"
    text = p.read_text()
    if bad.startswith("[[rule]]") or bad.startswith("[[condition]]"):
        text = text.replace("[[condition]]", bad + "\n\n[[condition]]", 1)
    elif bad.startswith("[tuned"):
        text = text + "\n" + bad + "\n"
    elif bad.startswith("criteria"):
        text = text.replace("criteria = { no_fall = true }", bad)
    else:
        text = bad + "\n" + text
    p.write_text(text)
    with pytest.raises(CompositionError, match=message) as e:
        load_composition(str(p))
    assert str(p) in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("change, message", [
    ({"interface": "report"}, "controllers differ"),
    ({"cpg_feedback": 0.5}, "different CPG load feedback"),
])
def test_behaviours_that_cannot_share_a_batch_are_refused(tmp_path, change, message):
    """The behaviours of one composition run in one batch of worlds with one controller layout and
    one CPG: a behaviour with another interface or another load feedback is a one-line error."""
    comp = _comp(tmp_path, 0.3)
    spec = ControllerSpec(hidden=SPEC.hidden, interface=change.get("interface", "extended"))
    np.savez(tmp_path / "bold.npz", genome=neutral_genome(spec), task="walk-to-light", hidden=np.asarray(spec.hidden),
             **{k: np.asarray(v) for k, v in change.items()})
    with pytest.raises(CompositionError, match=message) as e:
        Composer(comp)
    assert "\n" not in str(e.value)
