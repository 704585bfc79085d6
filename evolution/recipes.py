"""Recipes: per task, the evolution that ``dogevo evolve TASK`` runs with no options, fixed before
it runs (EvolveConfig fields; a TOML file and the command line's options override them). Each
trains on starts drawn afresh every generation and selects its best on validation starts, so that
what it reports, on held-out starts (``dogevo eval DIR --starts 64``), is neither trained nor
selected on. docs/results.md gives what each recipe reaches, from several seeds.

Tasks without a recipe run EvolveConfig's defaults on their named training conditions.
"""

from __future__ import annotations

# every 5 generations the candidates are selected on the validation starts, and a run whose choice
# succeeds on 31 of the 32 (0.95), and on 31 of 32 others drawn for the check, stops there: the
# budget is spent where success is not yet reached (docs/results.md: follow-light and swim stop at 5)
DRAWN = {"train_starts": 16, "validation_starts": 32, "candidates": 8, "stop_success": 0.95, "stop_every": 5}
# separable CMA-ES: every individual of a generation is ranked on the same draw of starts, and its
# mean (a candidate for selection on validation) averages the noise of the draws; at equal budgets
# it beat the RCGA on stand (92% against 86% median of three seeds) and stand-up (73% against 36%,
# at 2 ms)
CMA = {"optimizer": "cma", "cma_diagonal": True}
# the physics at 4 ms: the behaviours keep their rates at the nominal 2 ms and refined 1 ms
COARSE = {"timestep": 0.004}

RECIPES = {
    # the neutral genome already stands stiffly; pushes up to 60 N topple it on about a quarter of
    # the starts: evolution tunes the posture and the servos' use around it
    "stand": {**DRAWN, **CMA, **COARSE, "init": "neutral", "population": 32, "generations": 12, "sigma0": 0.1,
              "f1_stood_bonus": 300.0},
    # continues a walk from watched staged runs on three named headings (behaviours/starts/) on drawn
    # starts: headings over the circle, friction, mass, servo strength and pushes
    # a dog down for 1 s stays down: its world is paused (pause_down_s, 1.36x on this population)
    # the OpenAI-style ES (antithetic pairs, centred ranks, Adam; sigma fixed at sigma0): at equal
    # budgets it reached 59, 57 and 64 of 64 held-out starts over seeds 0-2 where separable CMA-ES
    # reached 54, 54 and 48 (docs/evolution.md)
    "walk": {**DRAWN, "optimizer": "openai-es", **COARSE, "init": "starts/walk-staged", "population": 64,
             "generations": 20, "sigma0": 0.05, "pause_down_s": 1.0},
    # continues a walk-to-light from watched staged runs (behaviours/starts/) on drawn starts: lights
    # 1-3 m away at any bearing
    "walk-to-light": {**DRAWN, **CMA, **COARSE, "init": "starts/walk-to-light-staged", "population": 64,
                      "generations": 20, "sigma0": 0.05, "pause_down_s": 1.0},
    # continues the stand-up that the staged one (behaviours/starts/, from watched staged runs) became
    # under 64 x 30 more on drawn starts (starts/stand-up-continued), on drawn starts, with the F1
    # shaping it was evolved with. That stand-up stands with 12 of its 14 target outputs at their
    # limits, where small steps change nothing: its output layer is halved first, and the stood bonus
    # is weighed by the distance from the neutral posture. Over seeds 0-2 this took the validation
    # starts from 24, 24, 14 of 32 to 29, 31, 29 (docs/results.md)
    "stand-up": {**DRAWN, **CMA, **COARSE, "init": "starts/stand-up-continued", "init_output_scale": 0.5,
                 "population": 64, "generations": 30, "sigma0": 0.05, "f1_stood_bonus": 300.0, "f1_stood_ramp": True,
                 "f1_bonus_posture": 1.0},
    # continues a follow-light from watched staged runs (behaviours/starts/) on drawn starts: lights
    # 0.5-1.5 m away within 60 degrees of ahead, moving at 0.05-0.12 m/s
    "follow-light": {**DRAWN, **CMA, **COARSE, "init": "starts/follow-light-staged", "population": 64,
                     "generations": 20, "sigma0": 0.05, "pause_down_s": 1.0},
    # the water tasks continue the swimmers of watched staged runs (behaviours/starts/) on drawn
    # starts: headings, water density, mass, servo strength, pushes, noise; F3 with the task's head
    # penalty; nothing is paused (a dog in water is never down for good)
    **{task: {**DRAWN, **CMA, **COARSE, "init": f"starts/{task}-staged", "population": 64, "generations": 20,
              "sigma0": 0.05} for task in ("swim", "swim-left", "swim-right", "swim-to-light", "swim-follow-light")},
}
# swim-to-light trains and selects on 15 s episodes, where F3 already rewards closing on the light,
# and is judged on the task's 40 s: a third of the cost (its seed 0, evolved so, reaches the light
# within 40 s on 31 of 32 validation starts, and 32 of 64 within 15 s)
RECIPES["swim-to-light"]["episode_s"] = 15.0
# three water tasks at half the population, over seeds 0-2 on 64 held-out starts, for half the work:
# swim-follow-light 59, 58 and 58 (175/192) where 64 a generation reached 56, 54 and 58 (168/192);
# swim-right 64, 64 and 64 (192/192) against 59, 62 and 56 (177/192); swim-left 59, 58 and 52
# (169/192) against 59, 56 and 57 (172/192). Swim-to-light at 32 fell (seed 0: 49 against 59)
for _task in ("swim-left", "swim-right", "swim-follow-light"):
    RECIPES[_task]["population"] = 32
del _task


def recipe(task: str) -> dict:
    """The recipe's EvolveConfig fields for ``task`` ({} where it has none)."""
    return dict(RECIPES.get(task, {}))
