"""Shipped behaviours: each one loads by name and, on its task's evaluation conditions, gives exactly
the outcomes recorded in the manifest (and docs/results.md)."""

import os

import numpy as np
import pytest

from dog.controller import ControllerSpec
from evolution.evaluate import Evaluator
from evolution.tasks import get_task

SHIPPED = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                       "evolution", "behaviours")
NAMES = sorted(f[:-4] for f in os.listdir(SHIPPED) if f.endswith(".npz")) if os.path.isdir(SHIPPED) else []


@pytest.mark.skipif(not NAMES, reason="no behaviour shipped yet")
@pytest.mark.parametrize("name", NAMES)
def test_shipped_behaviour_gives_its_recorded_outcomes(name):
    """The genome shipped as NAME.npz, run on conditions it was not trained on, succeeds on exactly
    the conditions the manifest says (deterministic on the CPU), on at least half of them."""
    from evolution.behaviours import manifest

    with np.load(os.path.join(SHIPPED, f"{name}.npz")) as z:
        task = get_task(str(z["task"]))
        spec = ControllerSpec(hidden=tuple(int(h) for h in z["hidden"]))
        genome = z["genome"]
    assert task.name == name
    outcomes = Evaluator(task, 1, spec, conditions="evaluate").outcomes(genome[None])
    recorded = manifest()[name]["success"]
    assert [o["success"] for o in outcomes] == recorded
    assert np.mean(recorded) >= 0.5
