"""The report's fitness formulas against hand-computed values."""

import numpy as np
import pytest

from evolution import fitness as F


def test_f1_term_and_stood():
    """F1 summand: a torso 0.2 m high and level gives 200 + 1 + 1 = 202; stood needs > 140 mm and
    sin x + sin z > 1.8 (eqs. 8, 9)."""
    assert F.f1_term(0.2, 1.0, 1.0) == pytest.approx(202.0)
    assert F.f1_term(0.05, 0.0, 0.9) == pytest.approx(50.9)
    assert F.stood(0.15, 0.95, 0.9) and not F.stood(0.13, 1.0, 1.0) and not F.stood(0.2, 0.9, 0.85)
    assert F.f1_term(0.2, 1.0, 1.0, tilt_weight=100.0) == pytest.approx(400.0)  # the documented shaping option


def test_f2_term_with_fall_penalty():
    """F2 summand: 1.5 m from the light, facing it, upright: 150 - 10 = 140; facing away: 160; fallen
    (sin x + sin z < 1) adds the penalty of 100."""
    assert F.f2_term(1.5, 0.0, 1.0, 1.0) == pytest.approx(140.0)
    assert F.f2_term(1.5, np.pi, 1.0, 1.0) == pytest.approx(160.0)
    assert F.f2_term(1.5, 0.0, 0.2, 0.5) == pytest.approx(240.0)


def test_f3_term():
    """F3 summand: 0.8 m away, bearing 60 degrees, pitch 0, roll 90 degrees:
    80 - 30 * 0.5 - 15 * 1 - 15 * 0 = 50."""
    assert F.f3_term(0.8, np.deg2rad(60), 0.0, np.pi / 2) == pytest.approx(50.0)
