"""Arbitration between evolved controllers on the device: rules on sensed quantities choose each
world's behaviour; a switch copies that behaviour's genome into the world's row and blends the servo
targets from the old controller's to the new one's (the CPG state carries over unchanged)."""

import taichi as ti

from dog.controller import IN_HEIGHT, IN_LIGHT, IN_TILT, IN_WATER

from ..kernels import func_torso_spin

nd = ti.types.ndarray()

# sensed quantities a rule can test (see compose.QUANTITIES)
Q_UPRIGHT, Q_HEIGHT, Q_BEARING, Q_ABS_BEARING, Q_DISTANCE, Q_WATER, Q_TIME, Q_SPIN = range(8)
MAX_CLAUSES = 3  # per list: a rule's ``when`` and its ``enter`` clauses
# rule_i columns: behaviour, number of ``when`` clauses, number of ``enter`` clauses, then (quantity,
# op) per clause, the ``when`` ones first; op 0 is <, 1 is >. rule_f: the clauses' values, same order.
RI_BEHAVIOUR, RI_N, RI_N_ENTER, RI_CLAUSES = 0, 1, 2, 3
RI_N_COLS = 3 + 4 * MAX_CLAUSES


@ti.func
def func_quantity(w, q, t, sens: ti.template(), qvel: ti.template()):
    v = t
    if q == Q_UPRIGHT:
        v = sens[w, IN_TILT] + sens[w, IN_TILT + 1]
    elif q == Q_HEIGHT:
        v = sens[w, IN_HEIGHT] * 0.3
    elif q == Q_BEARING or q == Q_ABS_BEARING:
        v = ti.atan2(sens[w, IN_LIGHT + 2], sens[w, IN_LIGHT + 1]) * 57.29577951308232
        if q == Q_ABS_BEARING:
            v = ti.abs(v)
    elif q == Q_DISTANCE:
        v = sens[w, IN_LIGHT] * 5.0
    elif q == Q_WATER:
        v = sens[w, IN_WATER]
    elif q == Q_SPIN:
        v = func_torso_spin(w, qvel)
    return v


@ti.func
def func_switch(w, choice, t, dwell, bank: ti.template(), active: ti.template(), t_switch: ti.template(),
                ctrl: ti.template(), ctrl_hold: ti.template(), genome: ti.template()):
    """Hand world w over to behaviour ``choice`` if it differs from the active one and the active one
    has run for ``dwell`` s (or there is none yet, active = -1): hold the servo targets for the blend
    and copy the behaviour's genome ``bank[w, choice]`` into the world's row (each world has its own
    bank, so that variants of one behaviour can be evolved inside a composition, evolution.tune).
    The first behaviour starts unblended, as it was evolved (blending it in from the start posture's
    targets turned swim-left, +54 degrees in 10 s alone, into a right turn, -62 degrees): its switch
    time is set far in the past, so neither kernel_blend nor the dwell holds it."""
    if choice != active[w] and (active[w] < 0 or t - t_switch[w] >= dwell):
        t_switch[w] = t if active[w] >= 0 else t - 1e6
        active[w] = choice
        for u in range(ctrl.shape[1]):
            ctrl_hold[w, u] = ctrl[w, u]
        for g in range(genome.shape[1]):
            genome[w, g] = bank[w, choice, g]


@ti.kernel
def kernel_arbitrate(t: float, dwell: float, default: int, rule_i: nd, rule_f: nd, sens: nd, qvel: nd, bank: nd,
                     active: nd, t_switch: nd, ctrl: nd, ctrl_hold: nd, genome: nd):
    """Per world: the first rule whose clauses all hold names the behaviour (else ``default``); a world
    switches when that differs from its active one and it has run the active one for ``dwell`` s
    (or has none yet, active = -1). A rule's ``enter`` clauses must also hold for it to take over
    from another behaviour or at the start (hysteresis: enter below one threshold, stay until another)."""
    for w in range(active.shape[0]):
        choice = default
        found = 0
        for r in range(rule_i.shape[0]):
            if found == 0:
                ok = 1
                n = rule_i[r, RI_N]
                if active[w] != rule_i[r, RI_BEHAVIOUR]:
                    n += rule_i[r, RI_N_ENTER]
                for c in range(n):
                    v = func_quantity(w, rule_i[r, RI_CLAUSES + 2 * c], t, sens, qvel)
                    if rule_i[r, RI_CLAUSES + 2 * c + 1] == 0:
                        if not v < rule_f[r, c]:
                            ok = 0
                    elif not v > rule_f[r, c]:
                        ok = 0
                if ok == 1:
                    choice = rule_i[r, RI_BEHAVIOUR]
                    found = 1
        func_switch(w, choice, t, dwell, bank, active, t_switch, ctrl, ctrl_hold, genome)


@ti.kernel
def kernel_blend(t: float, blend: float, t_switch: nd, ctrl_hold: nd, ctrl: nd):
    """Servo targets move linearly from those held at the switch to the new controller's, over ``blend`` s."""
    for w in range(ctrl.shape[0]):
        a = 1.0
        if blend > 0:
            a = ti.min((t - t_switch[w]) / blend, 1.0)
        for u in range(ctrl.shape[1]):
            ctrl[w, u] = ctrl_hold[w, u] + a * (ctrl[w, u] - ctrl_hold[w, u])


# the evolved arbiter's inputs: the first seven quantities (not spin, added later: evolved arbiters
# keep their input size), scaled to about [-1, 1], then the active behaviour one-hot
# (MAX_BEHAVIOURS slots) so that it can keep a choice (hysteresis)
MAX_BEHAVIOURS = 4
N_QUANTITIES = 7
ARB_IN = N_QUANTITIES + MAX_BEHAVIOURS


@ti.func
def func_arbiter_input(w, i, t, duration, active, sens: ti.template(), qvel: ti.template()):
    v = 0.0
    if i < N_QUANTITIES:
        v = func_quantity(w, i, t, sens, qvel)
        if i == Q_UPRIGHT:
            v = v * 0.5
        elif i == Q_HEIGHT:
            v = v / 0.3
        elif i == Q_BEARING or i == Q_ABS_BEARING:
            v = v / 180.0
        elif i == Q_DISTANCE:
            v = v / 5.0
        elif i == Q_TIME:
            v = v / duration
    elif i - N_QUANTITIES == active:
        v = 1.0
    return v


@ti.kernel
def kernel_arbitrate_net(t: float, dwell: float, duration: float, n_beh: int, hidden: int, arb: nd, sens: nd,
                         qvel: nd, bank: nd, active: nd, t_switch: nd, ctrl: nd, ctrl_hold: nd, genome: nd):
    """Per world: a small tanh network (its weights ``arb[w]``: W1 (hidden, ARB_IN), b1, W2 (n_beh,
    hidden), b2, row-major) scores the behaviours from the scaled quantities and the active one; the
    highest score is the choice, taken over with the same dwell and hand-over as kernel_arbitrate."""
    for w in range(active.shape[0]):
        cur = active[w]
        o2 = hidden * ARB_IN + hidden  # where W2 starts
        choice = 0
        best = -1e30
        for o in range(n_beh):
            s = arb[w, o2 + n_beh * hidden + o]
            for j in range(hidden):
                a = arb[w, hidden * ARB_IN + j]
                for i in range(ARB_IN):
                    a += arb[w, j * ARB_IN + i] * func_arbiter_input(w, i, t, duration, cur, sens, qvel)
                s += arb[w, o2 + o * hidden + j] * ti.tanh(a)
            if s > best:
                best = s
                choice = o
        func_switch(w, choice, t, dwell, bank, active, t_switch, ctrl, ctrl_hold, genome)
