"""The task registry: disjoint conditions, seeded start perturbations, and stand-up's fall rule."""

import numpy as np

from dog.build import build_dog
from evolution.evaluate import Evaluator, joint_offsets
from evolution.tasks import TASKS, Condition, get_task


def test_training_and_evaluation_conditions_are_disjoint():
    """No task is evaluated on a condition it was trained on."""
    for task in TASKS.values():
        assert task.train and task.evaluate
        assert not set(task.train) & set(task.evaluate), task.name


def test_jitter_is_seeded_bounded_and_of_the_stated_size():
    """A condition's perturbation depends only on its seed, touches only hinge angles, stays inside
    the joint ranges, and has the stated standard deviation (within sampling error)."""
    model = build_dog()
    conds = [Condition("stand", jitter_deg=4.0, seed=s) for s in range(40)] + [Condition("stand")]
    a, b = joint_offsets(model, conds), joint_offsets(model, conds)
    assert np.array_equal(a, b) and not np.array_equal(a[0], a[1])
    assert np.all(a[:, :7] == 0) and np.all(a[-1] == 0)
    key = model.keyframe("stand")["qpos"]
    hinge = np.nonzero(a[0])[0]
    q = key + a
    lo = model.jnt_range[1:, 0]
    hi = model.jnt_range[1:, 1]
    assert np.all(q[:, 7:] >= np.minimum(lo, key[7:]) - 1e-12) and np.all(q[:, 7:] <= np.maximum(hi, key[7:]) + 1e-12)
    assert abs(np.std(a[:40, hinge]) - np.deg2rad(4.0)) < 0.15 * np.deg2rad(4.0)


def test_stand_up_counts_no_fall_before_standing():
    """A dog that lies still (zero genome: no stand-up) neither stands nor 'falls': for stand-up a
    fall is one after having stood."""
    task = get_task("stand-up")
    ev = Evaluator(task, 1, conditions=task.train[:1])
    o = ev.outcomes(np.zeros((1, ev.spec.genome_length)))[0]
    assert not o["stood"] and not o["fell"] and not o["success"]


def test_mixed_start_postures_run_each_world_as_alone():
    """A batch whose conditions start from different postures (stand-up trains lying and standing)
    gives every world the fitness it gets in a batch of its posture alone: worlds are independent."""
    task = get_task("stand-up")
    lying = [c for c in task.train if c.posture == "lie-right"][:1]
    standing = [c for c in task.train if c.posture == "stand"][:1]
    assert lying and standing
    mixed = Evaluator(task, 1, conditions=tuple(lying + standing))
    g = np.zeros((1, mixed.spec.genome_length))
    both = mixed.run(g)[:, 0]
    alone = [Evaluator(task, 1, conditions=(c,)).run(g)[0, 0] for c in lying + standing]
    assert np.array_equal(both, alone)
    assert both[1] < both[0]  # the standing start scores the higher F1 (minimisation form: lower)
