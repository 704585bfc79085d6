"""The modified Hopf CPG: limit cycle, stance and swing timing, and the phase pattern of each gait."""

import subprocess
import sys

import numpy as np
import pytest

from dog.cpg import GAIT_PHASES, GAITS, phase_lags, run_free, stance_onsets


def test_limit_cycle_radius_is_sqrt_mu():
    """Uncoupled, every oscillator settles on a circle of radius sqrt(mu) (within 1%), for mu = 2."""
    t, x, y = run_free("trot", 10.0, mu=2.0, coupling=0.0, init="random")
    r = np.sqrt(x[-300:] ** 2 + y[-300:] ** 2)
    assert np.all(np.abs(r / np.sqrt(2.0) - 1) < 0.01)


@pytest.mark.parametrize("gait", GAITS)
def test_coupled_gait_amplitude_follows_mu(gait):
    """Coupled and locked, the swing amplitude (max |x|) is sqrt(mu) within 5% for mu = 0.25 and 1
    (8% for gallop's rotation coupling), and below 0.35 rad for mu = 0.04: the coupling sets phases,
    not amplitudes (with a zero diagonal the trot swung 0.58 rad at mu = 0.04)."""
    tol = 0.08 if gait == "gallop" else 0.05
    for mu in (0.25, 1.0):
        t, x, y = run_free(gait, 20.0, mu=mu)
        amp = np.max(np.abs(x[-500:]), axis=0)
        assert np.all(np.abs(amp / np.sqrt(mu) - 1) < tol), (mu, amp)
    t, x, y = run_free(gait, 20.0, mu=0.04)
    assert np.all(np.max(np.abs(x[-500:]), axis=0) < 0.35)


def test_coupled_trot_stops_at_mu_zero():
    """mu = 0 stops the legs: the locked trot decays towards rest (radius below 0.1 after 10 s)."""
    t, x, y = run_free("trot", 10.0, mu=0.0)
    assert np.max(np.hypot(x[-100:], y[-100:])) < 0.1


def test_stance_and_swing_half_periods():
    """Uncoupled, the stance half (y > 0) lasts pi / omega_stance and the swing half pi / omega_swing (5%)."""
    ws, ww = 3.0, 9.0
    t, x, y = run_free("trot", 20.0, dt=0.002, w_stance=ws, w_swing=ww, coupling=0.0, init="random")
    up = stance_onsets(t, y)[0]
    down = stance_onsets(t, -y)[0]
    up, down = up[up > 5], down[down > 5]
    stance = np.mean([d - u for u in up for d in down if 0 < d - u < 2 * np.pi / ws])
    swing = np.mean([u - d for d in down for u in up if 0 < u - d < 2 * np.pi / ww])
    assert stance == pytest.approx(np.pi / ws, rel=0.05)
    assert swing == pytest.approx(np.pi / ww, rel=0.05)


@pytest.mark.parametrize("seed", [0, 3])
@pytest.mark.parametrize("gait", GAITS)
def test_gait_phase_lags(gait, seed):
    """Coupled, the measured phase of every leg relative to LF is within 10 degrees of the gait's target:
    from random states for trot, pace, bound and gallop; for the bistable walk from phases perturbed
    by up to 0.3 rad around the lateral-sequence pattern (which the coupling then restores)."""
    t, x, y = run_free(gait, 20.0, seed=seed, init="gait" if gait == "walk" else "random")
    lags, _ = phase_lags(t, y)
    err = (lags - np.array(GAIT_PHASES[gait]) + 0.5) % 1.0 - 0.5
    assert np.max(np.abs(err)) * 360 < 10.0


def test_cpg_command_writes_the_arrays(tmp_path):
    """`dogevo cpg` writes t (T,), x and y (T, 4) and the parameters it used."""
    out = tmp_path / "c.npz"
    r = subprocess.run([sys.executable, "-m", "evolution.cli", "cpg", "--gait", "bound", "--duration", "5",
                        "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    d = np.load(out)
    assert d["t"].shape == (500,) and d["x"].shape == (500, 4) and d["y"].shape == (500, 4)
    assert float(d["mu"]) == 1.0 and float(d["omega_stance"]) == pytest.approx(2 * np.pi)
    bad = subprocess.run([sys.executable, "-m", "evolution.cli", "cpg", "--duration", "-1", "--out", str(out)],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "positive" in bad.stderr and "Traceback" not in bad.stderr
