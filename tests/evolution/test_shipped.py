"""Shipped behaviours: each one loads by name and, on starts drawn afresh from its task's
distribution, clears the success rate measured for it on 64 other held-out starts, whatever CPU
rounds it."""

import pytest

from evolution.behaviours import manifest, shipped_names
from evolution.measure import measure_behaviour
from evolution.starts import least_successes

N_STARTS = 16
CHECK_SEED = 1  # record.py measures on seed 0: these starts are other draws of the same held-out stream
NAMES = shipped_names()


@pytest.mark.skipif(not NAMES, reason="no behaviour shipped yet")
@pytest.mark.parametrize("name", NAMES)
def test_shipped_behaviour_clears_its_measured_rate(name):
    """NAME on 16 starts drawn from its task's distribution (held-out stream, seed 1; its rate was
    measured on seed 0), every joint of every start nudged by 1e-6 rad (a stand-in for another
    CPU's rounding), succeeds at least as often as a behaviour at its measured rate should: the 0.1%
    quantile of Binomial(16, p), p the lower end of the measured rate's Wilson 95% interval, and at
    most 15 of 16, so that no single start can fail the suite."""
    rec = manifest()[name]["measured"]["nominal"]
    assert rec["starts"] >= 64 and rec["stream"] == "test" and rec["seed"] != CHECK_SEED
    r = measure_behaviour(name, N_STARTS, seed=CHECK_SEED, nudge=1e-6)
    need = least_successes(rec["success_rate"], rec["starts"], N_STARTS)
    assert r["successes"] >= need, (f"{name}: {r['successes']}/{N_STARTS} on fresh starts, measured "
                                    f"{rec['successes']}/{rec['starts']}: at least {need} expected")


def test_every_shipped_behaviour_has_a_measured_rate_on_both_physics():
    """The manifest gives each shipped behaviour its success on 64 held-out starts under the nominal
    and the refined physics (and, on land, in MuJoCo), as a proportion with a Wilson interval that
    contains it."""
    from evolution.behaviours import load_behaviour

    m = manifest()
    for name in NAMES:
        land = load_behaviour(name)[0].env == "land"
        for physics in ("nominal", "refined") + (("mujoco",) if land else ()):
            r = m[name]["measured"][physics]
            lo, hi = r["success_ci"]
            assert r["starts"] >= 64 and r["successes"] == round(r["success_rate"] * r["starts"])
            assert lo <= r["success_rate"] <= hi
