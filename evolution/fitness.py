"""The report's fitness functions (docs/report.md §5), per control step, and their units.

Units (this project's reading of the report, which gives only eq. 8's mm): torso height y in millimetres
(eqs. 8, 10); distances d, D to the light in centimetres (eqs. 11, 12), so that the report's weights
(10 on cos theta_light; alpha = 30, beta = 15, gamma = 15) balance a few metres of distance.
Angles: theta_light is the bearing from the torso's heading to the light; theta' the pitch and
theta'' the roll of the torso, so cos theta' = cos theta'' = 1 level. sin theta_x and sin theta_z
of eqs. 9-10 are the tilt sensor's (1 upright).

    F1 = sum_t (y_t + sin theta_x + sin theta_z)                     maximised (minimised as -F1)
    F2 = sum_t (d_t - 10 cos theta_light + P_t)                      minimised
    F3 = sum_t (D_t - 30 cos theta_t - 15 cos theta'_t - 15 cos theta''_t)   minimised

P_t (the fall penalty of eq. 11) is FALL_PENALTY per step while the dog has fallen: its tilt
sin theta_x + sin theta_z below FALLEN_TILT. These functions are the reference; the evaluator
accumulates the same terms on the device (``kernels.kernel_accumulate``).

Shaping option (off by default): with y in mm, eq. 10's height term outweighs its two tilt terms
about 100 to 1, and evolution raises the torso without righting it. ``f1_tilt_weight`` (EvolveConfig)
multiplies the tilt terms; 1 is the report's F1 exactly, about 100 balances the two.
A second F1 option, ``f1_stood_bonus`` (default 0, the report's F1), adds a constant per step while
eqs. 8 and 9 both hold: with height and tilt rewarded separately, evolution found dogs that stood
tall but leaned (roll ~40 deg) or stood level but crouched, and met both criteria only for moments;
the bonus rewards meeting them together, and for longer. With ``f1_stood_ramp`` the bonus is
weighted 2 t / T (t the time in the episode of length T, mean weight 1): a dog that stood for 40% of
the episode and sat down again before the end, as measured runs found, gains less than one that stands
up later and stays up, which is what the success criterion asks. With ``f1_calm_spin`` (rad/s,
default 0 = off) the bonus counts only while the torso also turns slower than that: the shipped
stand-up met eqs. 8-9 while rolling through upright at a median 2.6-3.0 rad/s, a state no other
behaviour could take over from (docs/results.md). With ``f1_bonus_tilt`` and ``f1_bonus_height`` (m;
default 0 = eqs. 8-9's own 1.8 and 0.14) the bonus asks for stricter thresholds than the equations:
the stand-up evolved with the equations' own stood leaning about 33 degrees at 0.15 m, where the
stand stands at 0.21 m within 11 degrees of level, and its gait's rocking took the tilt sum across
1.8 about half of the time. With ``f1_bonus_posture`` p (0-1, default 0 = off) each stood step's
bonus is times 1 - p m, m the mean square distance of the network's target outputs from the neutral
posture's (kernels.NEUTRAL_RAW; each over its farthest, so m is in [0, 1]): the stand-up evolved
without it stands in the corners of its outputs, 12 of the 14 at or near their limits.

Shaping option for F3 (on by default for the water tasks): eq. 12 rewards distance and a level
torso but nothing keeps the head out of the water, and at the report's density (970 kg/m^3) the
top of the head floats only 7 mm above the surface at rest: evolved paddling pushed it under 40-45%
of the time (swim, 13 generations, afloat 0.56-0.61). ``f3_head_penalty`` (EvolveConfig; task
default 100 for the water tasks, 0 is the report's F3) is added per step while the head is under
water, as F2's fall penalty is per step fallen.
"""

from __future__ import annotations

import numpy as np

STOOD_HEIGHT_MM = 140.0  # eq. 8
STOOD_TILT = 1.8  # eq. 9
FALLEN_TILT = 1.0
FALL_PENALTY = 100.0
ALPHA, BETA, GAMMA = 30.0, 15.0, 15.0


def f1_term(height_m, sin_x, sin_z, tilt_weight: float = 1.0, stood_bonus: float = 0.0):
    """Eq. 10's summand (to be maximised); tilt_weight 1 and stood_bonus 0 are the report's formula."""
    return (1000.0 * np.asarray(height_m) + tilt_weight * (np.asarray(sin_x) + sin_z)
            + stood_bonus * stood(height_m, sin_x, sin_z))


def stood(height_m, sin_x, sin_z):
    """Eqs. 8 and 9: torso above 140 mm and sin theta_x + sin theta_z > 1.8."""
    return (1000.0 * np.asarray(height_m) > STOOD_HEIGHT_MM) & (np.asarray(sin_x) + sin_z > STOOD_TILT)


def fallen(sin_x, sin_z):
    return np.asarray(sin_x) + sin_z < FALLEN_TILT


def f2_term(dist_m, bearing, sin_x, sin_z):
    """Eq. 11's summand (minimised), with the fall penalty."""
    return 100.0 * np.asarray(dist_m) - 10.0 * np.cos(bearing) + FALL_PENALTY * fallen(sin_x, sin_z)


def f3_term(dist_m, bearing, pitch, roll, head_under=False, head_penalty: float = 0.0):
    """Eq. 12's summand (minimised); head_penalty 0 is the report's formula."""
    return (100.0 * np.asarray(dist_m) - ALPHA * np.cos(bearing) - BETA * np.cos(pitch) - GAMMA * np.cos(roll)
            + head_penalty * np.asarray(head_under, float))
