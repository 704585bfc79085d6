"""Racing a generation over its drawn training starts (evolution/racing.py)."""

import numpy as np
import pytest

from evolution.config import ConfigError, EvolveConfig
from evolution.distributed import RayEvaluator
from evolution.evaluate import build_evaluator
from evolution.racing import RacingEvaluator, behind, survivors

BASE = dict(task="stand-up", population=8, generations=2, hidden=(4,), train_starts=4, episode_s=0.3, sigma0=0.5)


def test_survivors_score_as_without_racing_and_the_rest_rank_behind_them():
    """With 2 of 4 starts raced and half kept, the survivors are the best half by their mean over the
    first 2 starts, each scored its mean over all 4 as the plain evaluation scores it (the same
    draw, to 1e-9); every eliminated genome ranks behind every survivor, in the order of its mean
    over the first 2; the work done is (2 x 8 + 2 x 4) / (4 x 8) of the plain evaluation's."""
    plain_cfg = EvolveConfig(**BASE)
    race_cfg = EvolveConfig(**BASE, race_starts=2, race_keep=0.5)
    X = np.random.default_rng(3).normal(0.0, 0.5, (8, plain_cfg.controller.genome_length))
    plain = build_evaluator(plain_cfg, 8)
    race = build_evaluator(race_cfg, 8)
    assert isinstance(race, RacingEvaluator)
    f_plain = plain.evaluate(X, generation=1)
    f_race = race.evaluate(X, generation=1)
    assert race.steps_done * 32 == plain.steps_done * 24
    f_first = race.first.evaluate(X)  # its conditions are still generation 1's first two starts
    kept = np.argsort(f_first, kind="stable")[:4]
    out = np.argsort(f_first, kind="stable")[4:]
    assert np.all(np.isfinite(f_plain))
    np.testing.assert_allclose(f_race[kept], f_plain[kept], rtol=1e-9)
    assert f_race[out].min() > f_race[kept].max()
    assert list(np.argsort(f_race[out], kind="stable")) == list(np.argsort(f_first[out], kind="stable"))


def test_behind_moves_the_eliminated_past_the_worst_survivor_and_keeps_nan():
    """behind: the eliminated end strictly behind the worst finite survivor, in their own order and
    at the same spacing; a NaN (diverged) stays NaN; already behind, nothing moves."""
    f = np.array([5.0, 1.0, 3.0, np.nan, 2.0, 4.0])
    g = behind(f, kept=np.array([1, 4]), out=np.array([2, 5, 0, 3]))
    assert g[[2, 5, 0]].min() > g[[1, 4]].max()
    np.testing.assert_allclose(np.diff(g[[2, 5, 0]]), np.diff(f[[2, 5, 0]]))
    assert np.isnan(g[3]) and list(g[[1, 4]]) == [1.0, 2.0]
    assert list(behind(f, kept=np.array([1]), out=np.array([0, 2])))[:3] == [5.0, 1.0, 3.0]
    assert survivors(8, 0.5) == 4 and survivors(5, 0.5) == 3 and survivors(3, 0.01) == 1


@pytest.mark.parametrize("bad", [dict(race_starts=4), dict(race_starts=-1), dict(race_starts=2, race_keep=1.0),
                                 dict(race_starts=2, race_keep=0.0), dict(race_starts=2, train_starts=0)])
def test_racing_needs_a_split_of_the_drawn_starts(bad):
    """race_starts must leave starts on both sides of the split of train_starts; race_keep is a share
    strictly between 0 and 1."""
    with pytest.raises(ConfigError):
        EvolveConfig(**{**BASE, **bad})


def test_racing_is_refused_on_ray():
    """Racing ranks a whole generation at once: with --ray it is a ConfigError, before any cluster
    is started."""
    with pytest.raises(ConfigError, match="race_starts"):
        RayEvaluator(EvolveConfig(**BASE, race_starts=2), 8)
