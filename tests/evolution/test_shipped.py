"""Shipped behaviours: each one loads by name and, on its task's evaluation conditions, gives exactly
the outcomes recorded for this platform (evolution/platforms.json; the manifest and docs/results.md
hold those of the machine it evolved on)."""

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
    the conditions recorded for this platform's fingerprint (deterministic on one CPU model; two
    models round differently and land runs are chaotic, evolution/platform.py). On a platform
    never recorded it still succeeds on at least half of them, the report's claim, as it did on
    the machine it evolved on."""
    from evolution.behaviours import manifest
    from evolution.platform import cpu_name, recorded_here

    with np.load(os.path.join(SHIPPED, f"{name}.npz")) as z:
        task = get_task(str(z["task"]))
        spec = ControllerSpec(hidden=tuple(int(h) for h in z["hidden"]))
        genome = z["genome"]
    assert task.name == name
    outcomes = Evaluator(task, 1, spec, conditions="evaluate").outcomes(genome[None])
    got = [bool(o["success"]) for o in outcomes]
    here = recorded_here()
    if here is not None and name in here["behaviours"]:
        assert got == here["behaviours"][name]
    else:
        assert np.mean(got) >= 0.5, f"{name} succeeded on {got} on {cpu_name()}, a platform never recorded"
    assert np.mean(manifest()[name]["success"]) >= 0.5
