"""Shipped compositions: each runs by name and, on starts drawn afresh from its distribution,
clears the success rate measured for it on 64 other held-out starts, whatever CPU rounds it."""

import pytest

from evolution.composition.compose import composition_manifest, load_composition, shipped_compositions
from evolution.measure import measure_composition
from evolution.starts import least_successes

N_STARTS = 8
CHECK_SEED = 1
NAMES = shipped_compositions()


@pytest.mark.skipif(not NAMES, reason="no composition shipped yet")
@pytest.mark.parametrize("name", NAMES)
def test_shipped_composition_clears_its_measured_rate(name):
    """The shipped composition NAME (its rules, its behaviours, those tuned inside it) on 8 starts
    drawn from its distribution (held-out stream, seed 1; measured on seed 0), every joint nudged by
    1e-6 rad, succeeds at least as often as the 0.1% quantile of Binomial(8, p) at the lower end of
    its measured Wilson interval, and at most 7 of 8; and every start ran a recorded sequence of
    its behaviours."""
    rec = composition_manifest()[name]["measured"]["nominal"]
    assert rec["starts"] >= 64 and rec["seed"] != CHECK_SEED
    comp = load_composition(name)
    r = measure_composition(comp, N_STARTS, seed=CHECK_SEED, nudge=1e-6)
    need = least_successes(rec["success_rate"], rec["starts"], N_STARTS)
    assert r["successes"] >= need, f"{name}: {r['successes']}/{N_STARTS}, measured {rec['successes']}/{rec['starts']}"
    names = {b for b, _ in comp.behaviours}
    assert all(o["behaviours"] and {b for b, _ in o["behaviours"]} <= names for o in r["outcomes"])
