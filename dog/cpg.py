"""Four coupled modified Hopf oscillators (docs/report.md §4.2, eqs. 5-7; Righetti and Ijspeert 2008).

    dx_i/dt = alpha (mu - r_i^2) x_i - omega_i y_i                      (+ phase coupling, gallop)
    dy_i/dt = beta  (mu - r_i^2) y_i + omega_i x_i + sum_j k_ij y_j + u_i    (k_ii: see coupling_terms)
    omega_i = omega_stance / (exp(-B y_i) + 1) + omega_swing / (exp(B y_i) + 1)

Order of the oscillators: LF, RF, LH, RH. y > 0 is the stance phase (half-period
pi / omega_stance), y < 0 the swing phase (pi / omega_swing). Integration: classical RK4 with
``substeps`` steps per call of ``step`` (the control period), accurate to O(h^4).

Sensory feedback (switchable, ``feedback`` in [0, 1], off by default): while foot i is loaded
and its oscillator is at or past the end of stance (y_i <= 0), u_i cancels the part of dy_i/dt that
would take it into the swing half, ``u_i = -feedback * contact_i * min(dy_i/dt, 0)``, so a loaded
leg is held in stance until it is unloaded (after Righetti and Ijspeert's stance-holding feedback).

Gaits: trot, pace, bound and walk use Righetti and Ijspeert's sign matrices K (k_ij = coupling *
K_ij, acting on y); gallop, which that paper lacks, uses rotation coupling
``d(x_i, y_i) += coupling * sum_j (R(phi_j - phi_i) (x_j, y_j) - (x_i, y_i))`` that imposes chosen
phase offsets (a transverse gallop: LF 0, RF 0.1, LH 0.5, RH 0.6 of a period).

The walk matrix is bistable: it holds quarter-period offsets in either order, the lateral-sequence
walk of dogs (LF 0, RH 0.25, RF 0.5, LH 0.75) or the diagonal-sequence one, and from random states
it takes tens of cycles to pick one. ``init="gait"`` (the default) starts the oscillators on the
limit cycle at the gait's phases, which selects the lateral-sequence walk; trot, pace, bound and
gallop also lock from random states (``init="random"``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SIGN_MATRICES = {
    "trot": [[0, -1, -1, 1], [-1, 0, 1, -1], [-1, 1, 0, -1], [1, -1, -1, 0]],
    "pace": [[0, -1, 1, -1], [-1, 0, -1, 1], [1, -1, 0, -1], [-1, 1, -1, 0]],
    "bound": [[0, 1, -1, -1], [1, 0, -1, -1], [-1, -1, 0, 1], [-1, -1, 1, 0]],
    "walk": [[0, -1, 1, -1], [-1, 0, -1, 1], [-1, 1, 0, -1], [1, -1, -1, 0]],
}
GALLOP_PHASES = (0.0, 0.1, 0.5, 0.6)  # fractions of a period, LF RF LH RH
# the phase of each leg relative to LF that each gait produces (fractions of a period)
GAIT_PHASES = {"trot": (0.0, 0.5, 0.5, 0.0), "pace": (0.0, 0.5, 0.0, 0.5), "bound": (0.0, 0.0, 0.5, 0.5),
               "walk": (0.0, 0.5, 0.75, 0.25), "gallop": GALLOP_PHASES}
GAITS = tuple(GAIT_PHASES)
OSCILLATORS = ("hopf", "sine")
SINE_MIN_AMPLITUDE = 1e-4  # rad: keeps a plain sine's phase while mu <= 0 asks for no motion


@dataclass(frozen=True)
class CPGParams:
    alpha: float = 10.0
    beta: float = 10.0
    b: float = 100.0
    coupling: float = 1.0
    gait: str = "trot"
    substeps: int = 4
    feedback: float = 0.0  # load feedback, 0 (off) to 1 (a loaded leg is fully held in stance)
    lift: float = 2.5  # swing lift gain of the joint mapping: knee bend = lift * max(0, -y) (dog.controller)
    oscillator: str = "hopf"  # "hopf" (eqs. 5-7) or "sine": the ablations' plain sine generator (sine_step)

    def __post_init__(self):
        if self.gait not in GAIT_PHASES:
            raise ValueError(f"unknown gait {self.gait!r}; choose one of {', '.join(GAITS)}")
        if self.oscillator not in OSCILLATORS:
            raise ValueError(f"unknown oscillator {self.oscillator!r}; choose one of {', '.join(OSCILLATORS)}")


def coupling_terms(gait: str):
    """(K (4, 4) or zeros, rotation matrices (4, 4, 2, 2) or None) for a gait.

    K is the gait's sign matrix with its diagonal set to minus the growth rate of the gait's own
    pattern (the largest real part of the sign matrix's eigenvalues: 3 for trot, pace and bound, 1
    for walk). With Righetti and Ijspeert's zero diagonal, the locked pattern sees sum_j k_ij y_j =
    3 c y_i, an extra growth that moves the limit cycle from mu to about mu + 3c / beta: mu = 0 would
    still swing the legs by half a radian. With k_ii = -3c the pattern settles at radius sqrt(mu)
    (mu = 0 stops the legs) and every other pattern still decays, at the same relative rate."""
    if gait in SIGN_MATRICES:
        S = np.asarray(SIGN_MATRICES[gait], float)
        return S - np.max(np.linalg.eigvals(S).real) * np.eye(4), None
    # a leg that starts its stance a fraction f of a period later is 2 pi f behind: rotate z_j by
    # phi_j - phi_i to get the state oscillator i should have
    phi = 2 * np.pi * np.asarray(GALLOP_PHASES)
    d = phi[None, :] - phi[:, None]
    R = np.stack([np.stack([np.cos(d), -np.sin(d)], -1), np.stack([np.sin(d), np.cos(d)], -1)], -2)
    return np.zeros((4, 4)), R


def derivative(x, y, mu, w_stance, w_swing, p: CPGParams, K, R, contact=0.0):
    """dx/dt, dy/dt for states x, y (..., 4) and parameters broadcastable to them; ``contact`` (..., 4)
    drives the load feedback when ``p.feedback`` > 0."""
    r2 = x * x + y * y
    by = np.clip(p.b * y, -60, 60)
    omega = w_stance / (np.exp(-by) + 1.0) + w_swing / (np.exp(by) + 1.0)
    dx = p.alpha * (mu - r2) * x - omega * y
    dy = p.beta * (mu - r2) * y + omega * x + p.coupling * (y @ K.T)
    if R is not None:
        z = np.stack([x, y], -1)  # (..., 4, 2)
        rz = np.einsum("ijab,...jb->...ia", R, z)  # sum_j R_ij z_j, j = i included
        cz = p.coupling * (rz - 4 * z)  # the j = i term of the sum is zero (R_ii = 1)
        dx, dy = dx + cz[..., 0], dy + cz[..., 1]
    if p.feedback > 0:
        hold = p.feedback * np.asarray(contact, float) * (y <= 0)
        dy = dy - hold * np.minimum(dy, 0.0)
    return dx, dy


def sine_step(x, y, mu, w_stance, w_swing, dt):
    """One control period of the ablations' plain sine generator, in place of eqs. 5-7: each leg's
    state turns at the constant rate omega = 2 w_stance w_swing / (w_stance + w_swing) (the Hopf
    cycle's period, with equal stance and swing halves) on a circle of radius sqrt(mu), reached at
    once. No coupling, no feedback, no limit-cycle dynamics: the legs keep the phases they start
    with (the gait's)."""
    omega = 2.0 * w_stance * w_swing / (w_stance + w_swing)
    th = np.arctan2(y, x) + omega * dt
    r = np.maximum(np.sqrt(np.maximum(mu, 0.0)), SINE_MIN_AMPLITUDE)
    return r * np.cos(th), r * np.sin(th)


class CPG:
    """A batch of CPGs: state x, y of shape (n, 4); step(dt) integrates one control period."""

    def __init__(self, n: int = 1, params: CPGParams | None = None, seed: int = 0, init: str = "gait",
                 mu: float = 1.0):
        self.p = params or CPGParams()
        self.K, self.R = coupling_terms(self.p.gait)
        rng = np.random.default_rng(seed)
        if init == "gait":
            # on the limit cycle, a leg that lags by a fraction f of a period is 2 pi f behind
            th = -2 * np.pi * np.asarray(GAIT_PHASES[self.p.gait]) + rng.uniform(-0.3, 0.3, (n, 4))
            self.x, self.y = np.sqrt(mu) * np.cos(th), np.sqrt(mu) * np.sin(th)
        elif init == "random":
            self.x = rng.uniform(-0.1, 0.1, (n, 4))
            self.y = rng.uniform(-0.1, 0.1, (n, 4))
        else:
            raise ValueError(f"init must be 'gait' or 'random', not {init!r}")

    def step(self, dt, mu, w_stance, w_swing, contact=0.0):
        """Integrate one control period; ``contact`` (n, 4) feeds the load feedback if it is on."""
        if self.p.oscillator == "sine":
            self.x, self.y = sine_step(self.x, self.y, mu, w_stance, w_swing, dt)
            return self.x, self.y
        h = dt / self.p.substeps

        def f(x, y):
            return derivative(x, y, mu, w_stance, w_swing, self.p, self.K, self.R, contact)

        x, y = self.x, self.y
        for _ in range(self.p.substeps):
            k1 = f(x, y)
            k2 = f(x + 0.5 * h * k1[0], y + 0.5 * h * k1[1])
            k3 = f(x + 0.5 * h * k2[0], y + 0.5 * h * k2[1])
            k4 = f(x + h * k3[0], y + h * k3[1])
            x = x + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            y = y + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        self.x, self.y = x, y
        return x, y


def run_free(gait: str, duration: float, dt: float = 0.01, mu: float = 1.0, w_stance: float = 2 * np.pi,
             w_swing: float = 4 * np.pi, coupling: float | None = None, seed: int = 0, init: str = "gait"):
    """Free-running oscillators: t (T,), x and y (T, 4)."""
    params = CPGParams(gait=gait) if coupling is None else CPGParams(gait=gait, coupling=coupling)
    cpg = CPG(1, params, seed, init, mu)
    n = int(round(duration / dt))
    xs, ys = np.zeros((n, 4)), np.zeros((n, 4))
    for k in range(n):
        x, y = cpg.step(dt, mu, w_stance, w_swing)
        xs[k], ys[k] = x[0], y[0]
    return (np.arange(n) + 1) * dt, xs, ys


def stance_onsets(t, y):
    """Times at which y crosses zero upwards (start of stance), per oscillator (linear interpolation)."""
    out = []
    for i in range(y.shape[1]):
        a = y[:, i]
        k = np.where((a[:-1] < 0) & (a[1:] >= 0))[0]
        out.append(t[k] + (t[k + 1] - t[k]) * (-a[k]) / (a[k + 1] - a[k]))
    return out


def phase_lags(t, y, settle: float = 0.5):
    """Phase of each oscillator relative to LF (fractions of a period), from the stance onsets of the
    part after ``settle`` (fraction of the run)."""
    on = stance_onsets(t, y)
    ref = on[0][on[0] > t[int(settle * len(t))]]
    period = np.mean(np.diff(ref))
    lags = []
    for i in range(4):
        d = [((o - r) / period) % 1.0 for r in ref[:-1] for o in on[i][(on[i] >= r) & (on[i] < r + period)]]
        ang = 2 * np.pi * np.asarray(d)
        lags.append((np.angle(np.mean(np.exp(1j * ang))) / (2 * np.pi)) % 1.0)
    return np.array(lags), period
