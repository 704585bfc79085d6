"""Shipped compositions: each runs by name and, on its evaluation conditions, succeeds on exactly the
conditions recorded for this platform (evolution/platforms.json; evolution/compositions/manifest.json
and docs/results.md hold those of the machine they were tuned on)."""

import pytest

from evolution.compose import Composer, composition_manifest, load_composition

RECORDED = composition_manifest()


@pytest.mark.skipif(not RECORDED, reason="no composition outcomes recorded yet")
@pytest.mark.parametrize("name", sorted(RECORDED))
def test_shipped_composition_gives_its_recorded_outcomes(name):
    """The shipped composition NAME (its rules, its behaviours, those tuned inside it), run on
    conditions none of them was trained or tuned on, succeeds exactly where this platform's record
    says, with the behaviour sequences recorded there (deterministic on one CPU model, see
    evolution/platform.py). On a platform never recorded, rounding may flip one marginal
    condition: it succeeds on at least one, and on no fewer than one less than at tuning."""
    from evolution.platform import cpu_name, recorded_here

    out = Composer(load_composition(name)).run()
    got = [bool(o["success"]) for o in out]
    here = recorded_here()
    if here is not None and name in here["compositions"]:
        assert got == here["compositions"][name]["success"]
        assert [[b for b, _ in o["behaviours"]] for o in out] == here["compositions"][name]["behaviours"]
    else:
        least = max(1, sum(RECORDED[name]["success"]) - 1)
        assert sum(got) >= least, f"{name} succeeded on {got} on {cpu_name()}, a platform never recorded"
