"""Optimisers: they find known optima, respect bounds, treat NaN as worst, and resume exactly."""

import numpy as np
import pytest

from evolution.optim import PSO, RCGA, make_optimizer
from evolution.optim import operators as op


def sphere(X):
    return np.sum((X - 0.3) ** 2, axis=1)


def run(opt, f, evals):
    while opt.evaluations < evals:
        X = opt.ask()
        opt.tell(X, f(X))
    return opt.best


@pytest.mark.parametrize("crossover,generation,mutation", [
    ("arex", "jgg", "none"), ("rex", "jgg", "none"), ("spx", "jgg", "none"), ("undx", "mgg", "none"),
    ("blx", "elitist", "none"), ("sbx", "elitist", "polynomial")])
def test_rcga_finds_the_sphere_optimum(crossover, generation, mutation):
    """Every crossover with its usual generation model (SBX with its usual polynomial mutation) finds the
    optimum (0.3, ..., 0.3) of a 10-D sphere: below 1e-4 (REX/JGG: 1e-10) within 60,000 evaluations."""
    opt = RCGA(10, seed=1, bounds=(-2, 2), crossover=crossover, generation=generation, mutation=mutation)
    x, fx = run(opt, sphere, 60_000)
    assert fx < (1e-10 if crossover in ("rex", "arex") else 1e-4)
    assert np.allclose(x, 0.3, atol=0.02)


def test_arex_solves_rosenbrock():
    """AREX/JGG (the default) reaches 1e-8 on the 10-D Rosenbrock function within 100,000 evaluations,
    which plain REX/JGG does not in 200,000 (the rank-weighted centre follows the curved valley)."""
    def rosen(X):
        return np.sum(100 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1 - X[:, :-1]) ** 2, axis=1)

    _, fx = run(RCGA(10, seed=0, bounds=(-5, 5)), rosen, 100_000)
    assert fx < 1e-8


def test_pso_finds_the_sphere_optimum():
    """PSO reaches 1e-6 on a 5-D sphere within 20,000 evaluations."""
    _, fx = run(PSO(5, seed=0, bounds=(-2, 2)), sphere, 20_000)
    assert fx < 1e-6


def test_cma_adapter_finds_the_sphere_optimum():
    """The CMA-ES adapter (the reference) reaches 1e-10 on a 10-D sphere."""
    pytest.importorskip("cma")
    _, fx = run(make_optimizer("cma", 10, seed=0, bounds=(-2, 2)), sphere, 20_000)
    assert fx < 1e-10


def test_nan_counts_as_worst_and_bounds_hold():
    """NaN values never become the best; every candidate asked for lies inside the bounds."""
    opt = RCGA(4, seed=0, bounds=(-1, 1), pop_size=16)
    for _ in range(30):
        X = opt.ask()
        assert np.all(X >= -1) and np.all(X <= 1)
        f = sphere(X)
        f[::2] = np.nan
        opt.tell(X, f)
    assert np.isfinite(opt.best[1]) and opt.best[1] == pytest.approx(sphere(opt.best[0][None])[0])


def test_tell_rejects_foreign_candidates():
    """tell() only accepts the array the last ask() returned."""
    opt = RCGA(3, seed=0)
    X = opt.ask()
    with pytest.raises(ValueError):
        opt.tell(X + 1, sphere(X))


@pytest.mark.parametrize("name", ["rcga", "pso", "openai-es"])
def test_checkpoint_resumes_exactly(tmp_path, name):
    """Saving after 7 generations and loading into a fresh optimiser gives exactly the candidates and
    best of an uninterrupted run (RNG included)."""
    def make():
        return make_optimizer(name, 6, seed=5, bounds=(-3, 3))

    a = make()
    for _ in range(7):
        X = a.ask()
        a.tell(X, sphere(X))
    a.save(str(tmp_path / "ck.npz"))
    b = make()
    b.load(str(tmp_path / "ck.npz"))
    for _ in range(5):
        Xa, Xb = a.ask(), b.ask()
        assert np.array_equal(Xa, Xb)
        a.tell(Xa, sphere(Xa))
        b.tell(Xb, sphere(Xb))
    assert a.best[1] == b.best[1] and a.generation == b.generation == 12


def test_rex_keeps_the_parents_mean_and_covariance():
    """REX children have (in expectation) the mean and covariance of their parents."""
    rng = np.random.default_rng(0)
    P = rng.normal(size=(6, 3)) * [1.0, 2.0, 0.5]
    C = op.rex(rng, P, 200_000)
    np.testing.assert_allclose(C.mean(axis=0), P.mean(axis=0), atol=0.02)
    np.testing.assert_allclose(np.cov(C.T), np.cov(P.T), atol=0.05)


def test_reflection_keeps_points_inside():
    """Reflected points stay in the box and points inside are untouched."""
    X = np.array([[-1.5, 0.2, 3.7], [0.0, 0.5, -0.9]])
    Y = op.handle_bounds(X, -1.0, 1.0)
    assert np.all(np.abs(Y) <= 1.0)
    np.testing.assert_allclose(Y[1], X[1])
    np.testing.assert_allclose(Y[0], [-0.5, 0.2, -0.3])


def test_openai_es_samples_antithetic_pairs_and_descends_a_sphere():
    """The OpenAI-style ES samples theta +- sigma eps in pairs (their mean is theta exactly); its
    centred ranks span [-0.5, 0.5] and sum to zero; on a 10-D sphere from (2, ..., 2), 150
    generations of 20 bring the mean within 0.25 of the optimum (it starts 5.4 away; over seeds 0-4
    it ends 0.06-0.17 away, the floor its fixed sigma 0.3 and step 0.15 leave)."""
    from evolution.optim.openai_es import centred_ranks

    r = centred_ranks(np.array([3.0, -1.0, 2.0, 7.0]))
    assert r.tolist() == [0.5 / 1.5 - 0.5 + 0.5 / 1.5, -0.5, 0.5 / 1.5 - 0.5, 0.5] and r.sum() == pytest.approx(0.0)
    opt = make_optimizer("openai-es", 10, seed=3, bounds=(-5, 5), pop_size=20, x0=np.full(10, 2.0), sigma0=0.3)
    X = opt.ask()
    assert X.shape == (20, 10) and np.allclose(X.mean(axis=0), 2.0)
    assert np.allclose(X[:10] - 2.0, -(X[10:] - 2.0))
    for _ in range(150):
        X = opt.ask()
        opt.tell(X, sphere(X))
    assert np.linalg.norm(opt.center() - 0.3) < 0.25


def test_pso_continues_a_genome():
    """Given x0, the swarm starts as a cloud of spread sigma0 around it (mean within 3 standard errors)."""
    opt = make_optimizer("pso", 5, seed=1, bounds=(-4, 4), pop_size=400, x0=np.full(5, 1.0), sigma0=0.1)
    X = opt.ask()
    assert np.all(np.abs(X.mean(axis=0) - 1.0) < 3 * 0.1 / 20)
    assert X.std(axis=0) == pytest.approx(np.full(5, 0.1), rel=0.15)
