"""Recipes: each is a valid configuration of its task, and what it starts from ships with the package."""

from dataclasses import fields

from dog.controller import ControllerSpec
from evolution.config import EvolveConfig
from evolution.recipes import RECIPES, recipe
from evolution.run import start_genome


def test_every_recipe_is_a_configuration_whose_start_loads():
    """Every recipe names only EvolveConfig fields, builds a valid configuration of its task, trains
    on drawn starts and selects on validation starts, and its start genome (neutral, or a genome
    under evolution/behaviours/) loads with the recipe's controller size; recipe() returns a copy."""
    names = {f.name for f in fields(EvolveConfig)}
    for task, r in RECIPES.items():
        assert set(r) <= names, set(r) - names
        cfg = EvolveConfig(task=task, **r)
        assert cfg.train_starts > 0 and cfg.validation_starts > 0
        g = start_genome(cfg, ControllerSpec(hidden=cfg.hidden).genome_length)
        assert g.shape == (ControllerSpec(hidden=cfg.hidden).genome_length,)
    r = recipe("stand")
    r["population"] = 1
    assert RECIPES["stand"]["population"] != 1
