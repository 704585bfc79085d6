"""Per-step accumulation of fitness and outcome metrics on the device (one row of ``acc`` per world)."""

import taichi as ti

from dog.controller import IN_HEIGHT, IN_LIGHT, IN_TILT, N_OUT, NEUTRAL_RAW, OUT_TORSO
from dog.kernels import DM_BODY
from tiphys.layout import WORLD_LIVE, WORLD_PAUSED

from . import fitness as F

# acc columns
(A_FIT, A_STEPS, A_STOOD, A_STOOD_T, A_FELL, A_MIN_D, A_LAST_D, A_SUM_D, A_AFLOAT, A_SUM_D2, A_STOOD_N,
 A_DOWN_S) = range(12)
A_N = 12
KIND_F1, KIND_F2, KIND_F3 = 1, 2, 3

nd = ti.types.ndarray()


@ti.func
def func_torso_spin(w, qvel: ti.template()):
    """The torso's angular speed (rad/s): the norm of its free joint's angular velocity, qvel[w, 3:6]."""
    return ti.sqrt(qvel[w, 3] * qvel[w, 3] + qvel[w, 4] * qvel[w, 4] + qvel[w, 5] * qvel[w, 5])


@ti.kernel
def kernel_accumulate(kind: int, fall_after_stand: int, t: float, level: float, head: int, ha: float, hb: float,
                      hc: float, tilt_weight: float, head_penalty: float, stood_bonus: float, ramp_T: float,
                      calm_spin: float, bonus_tilt: float, bonus_height_mm: float, bonus_posture: float,
                      pause_down_s: float, dt: float, dmap: nd, sens: nd, raw: nd, qvel: nd, xpos: nd,
                      xmat: nd, lightpos: nd, acc: nd, failed: nd):
    """Add this control period's terms (from the sensors read at its start) to every world's row.

    ``fall_after_stand``: a fall counts only once the dog has stood (episodes that start lying).
    ``head`` is the head body, (ha, hb, hc) the semi-axes of its ellipsoid (centred on the body
    frame): the dog is afloat while the highest point of that ellipsoid is above the water level.

    The fitness is kept in minimisation form: -F1, F2, F3. ``tilt_weight`` multiplies F1's two tilt
    terms (1: the report's F1 exactly); ``head_penalty`` is added to F3 per step with the head under
    water (0: the report's F3 exactly); ``stood_bonus`` is subtracted from -F1 or F2 per step while
    eqs. 8 and 9 hold (0: the report's F1 and F2 exactly), times 2 t / ramp_T when ramp_T > 0, and
    with ``calm_spin`` > 0 only while the torso's angular speed (the free joint's, qvel[w, 3:6]) is
    below it, and only while the torso is above ``bonus_height_mm`` and the tilt sum above ``bonus_tilt``
    (eqs. 8-9's own thresholds, or stricter ones), and with ``bonus_posture`` > 0 times 1 - bonus_posture
    * the mean square of the network's target outputs (``raw``'s torso, neck, abduction and stride
    columns, each as its distance from the neutral posture's over the farthest it can be: 0 at the
    neutral posture, 1 at the limits farthest from it); see fitness.py. With ``pause_down_s`` > 0 a world
    fallen (a counted fall) for that long without a break is paused (``failed`` = WORLD_PAUSED): the
    physics skips it from then on and its terms go on accumulating at the pose it lies in (A_DOWN_S:
    the current fall's length, s; ``dt`` the control period)."""
    for w in range(acc.shape[0]):
        b = dmap[DM_BODY]
        h = sens[w, IN_HEIGHT] * 0.3
        sx = sens[w, IN_TILT]
        sz = sens[w, IN_TILT + 1]
        bearing = ti.atan2(sens[w, IN_LIGHT + 2], sens[w, IN_LIGHT + 1])
        roll = sens[w, IN_TILT + 2] * 1.5707963268
        pitch = sens[w, IN_TILT + 3] * 1.5707963268
        dx = lightpos[w, 0] - xpos[w, b][0]
        dy = lightpos[w, 1] - xpos[w, b][1]
        d = ti.sqrt(dx * dx + dy * dy)
        fall = 1.0 if sx + sz < F.FALLEN_TILT else 0.0
        R = xmat[w, head]
        top = xpos[w, head][2] + ti.sqrt((R[2, 0] * ha) ** 2 + (R[2, 1] * hb) ** 2 + (R[2, 2] * hc) ** 2)
        term = 0.0
        if kind == KIND_F1:
            term = -(1000.0 * h + tilt_weight * (sx + sz))
        elif kind == KIND_F2:
            term = 100.0 * d - 10.0 * ti.cos(bearing) + F.FALL_PENALTY * fall
        else:
            term = 100.0 * d - F.ALPHA * ti.cos(bearing) - F.BETA * ti.cos(pitch) - F.GAMMA * ti.cos(roll)
            if top <= level:
                term += head_penalty
        stood = 1.0 if (1000.0 * h > F.STOOD_HEIGHT_MM and sx + sz > F.STOOD_TILT) else 0.0
        earns = stood  # the bonus: stood, and for F1 also calm and stood by its own thresholds
        if kind == KIND_F1:
            if calm_spin > 0 and not func_torso_spin(w, qvel) < calm_spin:
                earns = 0.0
            if not (1000.0 * h > bonus_height_mm and sx + sz > bonus_tilt):
                earns = 0.0
            if bonus_posture > 0:
                ms = 0.0
                for k in ti.static(range(OUT_TORSO, N_OUT)):
                    e = (raw[w, k] - NEUTRAL_RAW[k]) / (1.0 + abs(NEUTRAL_RAW[k]))
                    ms += e * e
                earns *= 1.0 - bonus_posture * ms / (N_OUT - OUT_TORSO)
        if kind != KIND_F3:
            term -= stood_bonus * earns * (2.0 * t / ramp_T if ramp_T > 0 else 1.0)
        acc[w, A_FIT] = acc[w, A_FIT] + term
        acc[w, A_STEPS] = acc[w, A_STEPS] + 1.0
        acc[w, A_STOOD] = stood
        acc[w, A_STOOD_N] = acc[w, A_STOOD_N] + stood
        if stood > 0 and acc[w, A_STOOD_T] < 0:
            acc[w, A_STOOD_T] = t
        if fall_after_stand != 0 and acc[w, A_STOOD_T] < 0:  # starting lying, a fall is one after standing
            fall = 0.0
        acc[w, A_FELL] = ti.max(acc[w, A_FELL], fall)
        acc[w, A_DOWN_S] = (acc[w, A_DOWN_S] + dt) * fall
        if pause_down_s > 0 and acc[w, A_DOWN_S] >= pause_down_s and failed[w] == WORLD_LIVE:
            failed[w] = WORLD_PAUSED
        acc[w, A_MIN_D] = ti.min(acc[w, A_MIN_D], d)
        acc[w, A_LAST_D] = d
        acc[w, A_SUM_D] = acc[w, A_SUM_D] + d
        if top > level:
            acc[w, A_AFLOAT] = acc[w, A_AFLOAT] + 1.0
