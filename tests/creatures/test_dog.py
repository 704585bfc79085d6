"""The dog as a creature (creatures/dog.py): every dog task is a creature task, and through the
creature protocol the dog's fitness, measured successes and runs are the dog's own numbers."""

import numpy as np
import pytest

from creatures.dog import DogTask
from creatures.run import Recipe, evolve, load, measure, recordings
from creatures.tasks import get_task
from dog.controller import ControllerSpec, neutral_genome
from evolution.behaviours import load_behaviour
from evolution.evaluate import Evaluator
from evolution.measure import measure_behaviour
from evolution.starts import draw
from evolution.tasks import TASKS as DOG_TASKS


def test_every_dog_task_is_a_creature_task_with_the_dogs_controller():
    """get_task gives a DogTask for each of the dog's tasks, its network the dog's controller and its
    starting genome the neutral one; an unknown name's error lists the creatures' and the dog's."""
    for name in DOG_TASKS:
        t = get_task(name)
        assert isinstance(t, DogTask) and t.creature == "dog" and t.name == name and t.env == DOG_TASKS[name].env
        assert t.policy().genome_length == ControllerSpec().genome_length
    assert np.array_equal(get_task("walk").initial_genome(), neutral_genome(ControllerSpec()))
    with pytest.raises(ValueError, match="airship-to-goal.*the dog's: .*stand-up"):
        get_task("stand-on-head")


def test_the_fitness_through_the_creature_protocol_is_the_evaluators():
    """Two genomes on three drawn training starts of stand-up: the creature protocol's fitness per
    genome equals Evaluator.evaluate's on the same starts, bit for bit, and its draw is the dog's."""
    task, spec, g = load_behaviour("stand-up")
    G = np.stack([g, g + 0.05 * np.random.default_rng(1).standard_normal(g.shape)])
    t = get_task("stand-up")
    starts = t.draw(3, seed=4, stream="train", generation=2)
    conds = draw(task, 3, 4, "train", 2)
    assert starts.conds == conds
    ours = t.episodes().fitness(G, starts)
    theirs = Evaluator(task, 2, spec, conditions=conds).evaluate(G)
    assert np.array_equal(ours, theirs) and np.all(np.isfinite(ours))


def test_measure_gives_dogevo_evals_numbers():
    """The shipped stand on 6 held-out starts: creatures.run.measure's successes, fitness and stood
    fractions equal evolution.measure's (what `dogevo eval` prints), start by start."""
    ours = measure("stand", 6, seed=3)
    theirs = measure_behaviour("stand", 6, seed=3)
    assert ours["successes"] == theirs["successes"] and ours["success_ci"] == theirs["success_ci"]
    for a, b in zip(ours["outcomes"], theirs["outcomes"]):
        assert a["success"] == b["success"]
        assert a["final_distance"] == b["final_distance"]
        assert a["stood_fraction"] == b["stood_fraction"]


def test_a_creature_protocol_run_of_the_dog_is_a_dog_behaviour(tmp_path):
    """A run of stand-up through creatures.run (2 generations of 4) starts from the neutral genome,
    writes a best.npz that the dog's own loader reads with the same genome and controller, and its
    recordings are the dog's: the torso's path and a fixed light, one per start."""
    out = tmp_path / "su"
    s = evolve("stand-up", str(out), seed=2,
               recipe=Recipe(population=4, generations=2, train_starts=2, validation_starts=2, candidates=1,
                             sigma0=0.05))
    assert s["creature"] == "dog" and s["validation_starts"] == 2
    task, genome = load(str(out))
    dtask, spec, dgenome = load_behaviour(str(out))
    assert isinstance(task, DogTask) and task.spec == spec and dtask.name == "stand-up"
    assert np.array_equal(genome, dgenome)
    assert np.abs(genome - neutral_genome(spec)).max() < 1.0  # 2 generations at sigma 0.05 from it
    recs = recordings(str(out), 2)
    n_steps = round(task.duration_s / task.task.control_dt)
    assert len(recs) == 2 and recs[0]["body_pos"].shape[0] == n_steps
    assert recs[0]["measured_bodies"] == (recs[0]["model"].body("torso_front"),)
    assert np.ptp(recs[0]["light_pos"], axis=0).max() == 0.0
