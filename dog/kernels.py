"""The dog's control step on the device: light, sensors, ANN, CPG (RK4) and joint targets.

``kernel_control`` runs once per control period for every world, between physics steps, reading
the simulator's state arrays and writing its ``ctrl``: a population rollout never copies state
to numpy. Layout constants are in ``dog.controller``; ``dmap`` holds the dog's indices (DM_*).
"""

import taichi as ti

from tiphys.layout import CI_BODY1, CI_GEOM2

from .controller import (
    IN_CPG,
    IN_FEET,
    IN_HEIGHT,
    IN_JOINTS,
    IN_LIGHT,
    IN_TILT,
    IN_WATER,
    MU_RANGE,
    N_IN,
    N_OUT,
    OMEGA_RANGE,
    OUT_ABD,
    OUT_MU,
    OUT_NECK,
    OUT_OFFSET,
    OUT_TORSO,
    OUT_WST,
    OUT_WSW,
)
from .cpg import SINE_MIN_AMPLITUDE
from .light import CIRCLE, FIXED, LINE

vec3 = ti.math.vec3
nd = ti.types.ndarray()

# dmap layout: leg joint qpos addresses (16), leg actuators (16), torso actuators (3), neck actuators (3),
# paw geoms (4), torso body (1); legs in CPG order LF RF LH RH, joints root_x root_z upper_z lower_z
DM_LEG_Q, DM_LEG_A, DM_TORSO_A, DM_NECK_A, DM_PAW_G, DM_BODY = 0, 16, 32, 35, 38, 42
DM_N = 43
# cpg_f layout: K (16, row-major), rotation matrices (64: i, j, 2x2), alpha, beta, b, coupling, use rotation,
# feedback gain, swing lift gain, plain sine generator instead of the Hopf oscillators (1/0)
CF_K, CF_R, CF_ALPHA, CF_BETA, CF_B, CF_COUPLING, CF_ROT, CF_FEEDBACK, CF_LIFT = 0, 16, 80, 81, 82, 83, 84, 85, 86
CF_SINE = 87
CF_N = 88


@ti.func
def func_light_pos(w, t, light_f: ti.template()):
    kind = ti.cast(light_f[w, 0], ti.i32)
    p = vec3(light_f[w, 1], light_f[w, 2], light_f[w, 3])
    if kind == LINE:
        p = vec3(light_f[w, 1] + light_f[w, 4] * t, light_f[w, 2] + light_f[w, 5] * t, light_f[w, 3])
    elif kind == CIRCLE:
        a = light_f[w, 6] + light_f[w, 5] * t
        p = vec3(light_f[w, 1] + light_f[w, 4] * ti.cos(a), light_f[w, 2] + light_f[w, 4] * ti.sin(a), light_f[w, 3])
    elif kind != FIXED:  # waypoints
        s = light_f[w, 2] * t
        done = 0
        p = vec3(light_f[w, 9], light_f[w, 10], light_f[w, 1])
        for k in range(3):
            if done == 0:
                ax, ay = light_f[w, 3 + 2 * k], light_f[w, 4 + 2 * k]
                bx, by = light_f[w, 5 + 2 * k], light_f[w, 6 + 2 * k]
                seg = ti.sqrt((bx - ax) ** 2 + (by - ay) ** 2)
                if s <= seg and seg > 0:
                    p = vec3(ax + (bx - ax) * s / seg, ay + (by - ay) * s / seg, light_f[w, 1])
                    done = 1
                else:
                    s -= seg
    return p


@ti.func
def func_sensors(w, t, dmap: ti.template(), qpos: ti.template(), xpos: ti.template(), xmat: ti.template(),
                 subvol: ti.template(), con_i: ti.template(), ncon: ti.template(), light_f: ti.template(),
                 cpg: ti.template(), sens: ti.template(), lightpos: ti.template()):
    b = dmap[DM_BODY]
    R = xmat[w, b]
    p = xpos[w, b]
    lp = func_light_pos(w, t, light_f)
    for k in ti.static(range(3)):
        lightpos[w, k] = lp[k]
    # light: horizontal distance and bearing from the torso heading (positive to the left)
    dx, dy = lp[0] - p[0], lp[1] - p[1]
    dist = ti.sqrt(dx * dx + dy * dy)
    hx, hy = R[0, 0], R[1, 0]
    bearing = ti.atan2(hx * dy - hy * dx, hx * dx + hy * dy)
    inten = 1.0 / (1.0 + dist * dist)
    sens[w, IN_LIGHT] = ti.min(dist / 5.0, 1.0)
    sens[w, IN_LIGHT + 1] = ti.cos(bearing)
    sens[w, IN_LIGHT + 2] = ti.sin(bearing)
    sens[w, IN_LIGHT + 3] = inten * ti.max(0.0, ti.cos(bearing - 0.7853981634))
    sens[w, IN_LIGHT + 4] = inten * ti.max(0.0, ti.cos(bearing + 0.7853981634))
    # tilt: roll about the body x axis, pitch about the body lateral axis; sin(theta) = cos(tilt)
    roll = ti.atan2(R[2, 1], R[2, 2])
    pitch = ti.asin(ti.min(ti.max(R[2, 0], -1.0), 1.0))
    sens[w, IN_TILT] = ti.cos(roll)
    sens[w, IN_TILT + 1] = ti.cos(pitch)
    sens[w, IN_TILT + 2] = roll / 1.5707963268
    sens[w, IN_TILT + 3] = pitch / 1.5707963268
    sens[w, IN_HEIGHT] = p[2] / 0.3
    sens[w, IN_WATER] = 1.0 if subvol[w, b] > 0 else 0.0
    for k in range(16):
        sens[w, IN_JOINTS + k] = qpos[w, dmap[DM_LEG_Q + k]] / 1.5707963268
    for leg in range(4):
        touch = 0.0
        for c in range(ncon[w]):
            if con_i[w, c, CI_GEOM2] == dmap[DM_PAW_G + leg] and con_i[w, c, CI_BODY1] == 0:
                touch = 1.0
        sens[w, IN_FEET + leg] = touch
        sens[w, IN_CPG + leg] = cpg[w, 4 + leg]


@ti.func
def func_ann(w, layers: ti.template(), io: ti.template(), genome: ti.template(), sens: ti.template(),
             noise: ti.template(), act: ti.template(), raw: ti.template()):
    """Feed-forward tanh network on the sensors plus ``noise`` (the network's inputs only: what the
    fitness and the outcomes read stays exact); act (W, 2, width) holds the activations of two
    layers at a time. ``io`` is the interface (ControllerSpec.io_table): the sensors read, and per
    output the network output that sets it or, where -1, its fixed raw value."""
    for i in range(layers[0]):
        j = ti.cast(io[i], ti.i32)
        act[w, 0, i] = sens[w, j] + noise[w, j]
    k = 0
    src = 0
    for layer in range(layers.shape[0] - 1):
        n_in, n_out = layers[layer], layers[layer + 1]
        dst = 1 - src
        for o in range(n_out):
            s = 0.0
            for i in range(n_in):
                s += genome[w, k + o * n_in + i] * act[w, src, i]
            act[w, dst, o] = s
        k += n_in * n_out
        for o in range(n_out):
            act[w, dst, o] = ti.tanh(act[w, dst, o] + genome[w, k + o])
        k += n_out
        src = dst
    for o in range(N_OUT):
        j = ti.cast(io[N_IN + o], ti.i32)
        raw[w, o] = io[N_IN + N_OUT + o]
        if j >= 0:
            raw[w, o] = act[w, src, j]


@ti.func
def func_cpg_rate(x, y, mu, wst, wsw, feet, cpg_f: ti.template()):
    """dx/dt, dy/dt of the four coupled oscillators, load feedback included (dog/cpg.py has the equations)."""
    dx = ti.Vector([0.0, 0.0, 0.0, 0.0])
    dy = ti.Vector([0.0, 0.0, 0.0, 0.0])
    c = cpg_f[CF_COUPLING]
    for i in ti.static(range(4)):
        r2 = x[i] * x[i] + y[i] * y[i]
        by = ti.min(ti.max(cpg_f[CF_B] * y[i], -60.0), 60.0)
        om = wst / (ti.exp(-by) + 1.0) + wsw / (ti.exp(by) + 1.0)
        dx[i] = cpg_f[CF_ALPHA] * (mu[i] - r2) * x[i] - om * y[i]
        dy[i] = cpg_f[CF_BETA] * (mu[i] - r2) * y[i] + om * x[i]
        for j in ti.static(range(4)):
            dy[i] += c * cpg_f[CF_K + 4 * i + j] * y[j]
            if cpg_f[CF_ROT] > 0.5 and i != j:
                base = CF_R + 4 * (4 * i + j)
                dx[i] += c * (cpg_f[base] * x[j] + cpg_f[base + 1] * y[j] - x[i])
                dy[i] += c * (cpg_f[base + 2] * x[j] + cpg_f[base + 3] * y[j] - y[i])
        if y[i] <= 0.0:  # load feedback: a loaded leg at the end of stance is held there
            dy[i] -= cpg_f[CF_FEEDBACK] * feet[i] * ti.min(dy[i], 0.0)
    return dx, dy


@ti.func
def func_cpg_step(w, dt, substeps, mu, wst, wsw, feet, cpg_f: ti.template(), cpg: ti.template()):
    x = ti.Vector([cpg[w, 0], cpg[w, 1], cpg[w, 2], cpg[w, 3]])
    y = ti.Vector([cpg[w, 4], cpg[w, 5], cpg[w, 6], cpg[w, 7]])
    h = dt / substeps
    n_sub = substeps
    if cpg_f[CF_SINE] > 0.5:  # the ablations' plain sine generator (dog.cpg.sine_step) instead of RK4
        n_sub = 0
        omega = 2.0 * wst * wsw / (wst + wsw)
        for i in ti.static(range(4)):
            th = ti.atan2(y[i], x[i]) + omega * dt
            r = ti.max(ti.sqrt(ti.max(mu[i], 0.0)), SINE_MIN_AMPLITUDE)
            x[i] = r * ti.cos(th)
            y[i] = r * ti.sin(th)
    for _ in range(n_sub):
        k1x, k1y = func_cpg_rate(x, y, mu, wst, wsw, feet, cpg_f)
        k2x, k2y = func_cpg_rate(x + 0.5 * h * k1x, y + 0.5 * h * k1y, mu, wst, wsw, feet, cpg_f)
        k3x, k3y = func_cpg_rate(x + 0.5 * h * k2x, y + 0.5 * h * k2y, mu, wst, wsw, feet, cpg_f)
        k4x, k4y = func_cpg_rate(x + h * k3x, y + h * k3y, mu, wst, wsw, feet, cpg_f)
        x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
        y += h / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y)
    for i in ti.static(range(4)):
        cpg[w, i] = x[i]
        cpg[w, 4 + i] = y[i]


@ti.kernel
def kernel_control(t: float, dt: float, substeps: int, use_ann: int, spread: int, dmap: nd, layers: nd, io: nd,
                   cpg_f: nd,
                   genome: nd, act: nd, raw: nd, sens: nd, noise: nd, cpg: nd, light_f: nd, lightpos: nd, qpos: nd,
                   xpos: nd, xmat: nd, subvol: nd, con_i: nd, ncon: nd, ctrl: nd):
    """One control period of every world: sensors -> ANN -> CPG -> servo targets (ctrl). The world
    loop is spread over ``spread`` iterations per world (tiphys.runtime.backend.world_spread): as a plain
    loop over a population of 512 it ran on one core."""
    for tw in range(qpos.shape[0] * spread):
        if tw % spread != 0:
            continue
        w = tw // spread
        func_sensors(w, t, dmap, qpos, xpos, xmat, subvol, con_i, ncon, light_f, cpg, sens, lightpos)
        if use_ann != 0:
            func_ann(w, layers, io, genome, sens, noise, act, raw)
        mu = ti.Vector([0.0, 0.0, 0.0, 0.0])
        for i in ti.static(range(4)):
            mu[i] = MU_RANGE[0] + (MU_RANGE[1] - MU_RANGE[0]) * 0.5 * (raw[w, OUT_MU + i] + 1.0)
        wst = OMEGA_RANGE[0] + (OMEGA_RANGE[1] - OMEGA_RANGE[0]) * 0.5 * (raw[w, OUT_WST] + 1.0)
        wsw = OMEGA_RANGE[0] + (OMEGA_RANGE[1] - OMEGA_RANGE[0]) * 0.5 * (raw[w, OUT_WSW] + 1.0)
        feet = ti.Vector([sens[w, IN_FEET], sens[w, IN_FEET + 1], sens[w, IN_FEET + 2], sens[w, IN_FEET + 3]])
        func_cpg_step(w, dt, substeps, mu, wst, wsw, feet, cpg_f, cpg)
        for leg in ti.static(range(4)):
            flex = 1.0 if leg < 2 else -1.0
            x = cpg[w, leg]
            swing = cpg_f[CF_LIFT] * ti.max(0.0, -cpg[w, 4 + leg])
            ctrl[w, dmap[DM_LEG_A + 4 * leg]] = 0.5235987756 * raw[w, OUT_ABD + leg]
            ctrl[w, dmap[DM_LEG_A + 4 * leg + 1]] = 1.0471975512 * raw[w, OUT_OFFSET + leg] + x
            ctrl[w, dmap[DM_LEG_A + 4 * leg + 2]] = flex * swing
            ctrl[w, dmap[DM_LEG_A + 4 * leg + 3]] = -0.5 * flex * swing
        for k in ti.static(range(3)):
            ctrl[w, dmap[DM_TORSO_A + k]] = 0.7853981634 * raw[w, OUT_TORSO + k]
        ctrl[w, dmap[DM_NECK_A]] = 0.0872664626 * raw[w, OUT_NECK]
        ctrl[w, dmap[DM_NECK_A + 1]] = 0.872664626 * raw[w, OUT_NECK + 1]
        ctrl[w, dmap[DM_NECK_A + 2]] = 0.5235987756 * raw[w, OUT_NECK + 2]


@ti.kernel
def kernel_sense(t: float, dmap: nd, sens: nd, cpg: nd, light_f: nd, lightpos: nd, qpos: nd, xpos: nd, xmat: nd,
                 subvol: nd, con_i: nd, ncon: nd):
    """The sensors alone (as kernel_control reads them), e.g. to arbitrate before the first control period."""
    for w in range(qpos.shape[0]):
        func_sensors(w, t, dmap, qpos, xpos, xmat, subvol, con_i, ncon, light_f, cpg, sens, lightpos)
