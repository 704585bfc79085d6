"""Shipped compositions: each runs by name and, on its evaluation conditions, succeeds on exactly the
conditions recorded in evolution/compositions/manifest.json (and docs/results.md)."""

import json
import os

import pytest

from evolution.compose import SHIPPED, Composer, load_composition

MANIFEST = os.path.join(SHIPPED, "manifest.json")
RECORDED = json.load(open(MANIFEST, encoding="utf-8")) if os.path.exists(MANIFEST) else {}


@pytest.mark.skipif(not RECORDED, reason="no composition outcomes recorded yet")
@pytest.mark.parametrize("name", sorted(RECORDED))
def test_shipped_composition_gives_its_recorded_outcomes(name):
    """The shipped composition NAME (its rules, its behaviours, those tuned inside it), run on
    conditions none of them was trained or tuned on, succeeds exactly where the manifest says
    (deterministic on the CPU), with the behaviour sequence recorded there."""
    out = Composer(load_composition(name)).run()
    assert [o["success"] for o in out] == RECORDED[name]["success"]
    assert [[b for b, _ in o["behaviours"]] for o in out] == RECORDED[name]["behaviours"]
