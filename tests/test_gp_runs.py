"""The run term (wheelgp.gp.runs): exact likelihood, block-noise SGPR bound, regressors."""

import pickle

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, Matern, WhiteKernel
from sklearn.gaussian_process.kernels import ConstantKernel as C

from wheelgp.gp.fit import RestartingLBFGS
from wheelgp.gp.likelihood import (
    FastGaussianProcessRegressor,
    _dense_log_marginal_likelihood,
    fast_log_marginal_likelihood,
)
from wheelgp.gp.runs import RunBlocks, RunTerm, run_term_for
from wheelgp.sparse import SparseGPRegressor
from wheelgp.sparse.blocknoise import sgpr_bound_runs
from wheelgp.sparse.sgpr import sgpr_bound


def _rows(seed=0, runs=5, steps=30, d=2, shuffle=True):
    rng = np.random.default_rng(seed)
    run = np.repeat(np.arange(runs), steps)
    step = np.tile(np.arange(steps), runs)
    if shuffle:  # the blocks must not rely on rows of a run being adjacent
        order = rng.permutation(len(run))
        run, step = run[order], step[order]
    X = rng.uniform(-2, 2, (len(run), d))
    y = np.sin(X[:, 0]) + 0.3 * rng.normal(size=len(run))
    return X, y, run, step


def _drifting(seed, runs=20, steps=25):
    """Runs with a run-level input, a trajectory input and an OU drift of variance 0.49."""
    rng = np.random.default_rng(seed)
    run = np.repeat(np.arange(runs), steps)
    step = np.tile(np.arange(steps), runs)
    X = np.empty((len(run), 2))
    e = np.empty(len(run))
    a = np.exp(-1 / 20)
    for r in range(runs):
        X[run == r, 0] = rng.uniform(-2, 2)
        X[run == r, 1] = rng.uniform(-2, 2) + np.linspace(0, 1, steps) * rng.choice([-1, 1])
        d = np.zeros(steps)
        d[0] = rng.normal()
        for t in range(1, steps):
            d[t] = a * d[t - 1] + np.sqrt(1 - a * a) * rng.normal()
        e[run == r] = 0.7 * d
    y = np.sin(X[:, 1]) + 0.3 * X[:, 0] + e + 0.05 * rng.normal(size=len(run))
    return X, y, run, step


KERNEL = C(1.3) * RBF([0.8, 1.5]) + WhiteKernel(0.05)
TERM = RunTerm(offset=0.1, drift=0.2, time_scale=7.0)


def _numeric_gradient(value, theta, h=1e-5):
    return np.array(
        [(value(theta + h * e) - value(theta - h * e)) / (2 * h) for e in np.eye(len(theta))]
    )


def test_blocks_group_rows_by_run_wherever_they_are():
    X, y, run, step = _rows()
    blocks = RunBlocks(run, step)
    assert len(blocks) == 5
    K = blocks.dense(TERM)
    i, j = 0, int(np.flatnonzero((run == run[0]) & (step == step[0] + 3))[0])
    other = int(np.flatnonzero(run != run[0])[0])
    assert K[i, j] == pytest.approx(0.1 + 0.2 * np.exp(-3 / 7.0))
    assert K[i, i] == pytest.approx(TERM.new_run_variance)
    assert K[i, other] == 0.0
    assert np.all(np.linalg.eigvalsh(K) > -1e-12)


def test_exact_gradient_matches_finite_differences():
    X, y, run, step = _rows()
    blocks = RunBlocks(run, step)
    value, grad = fast_log_marginal_likelihood(KERNEL, X, y, 1e-10, True, None, blocks, TERM)
    n = KERNEL.n_dims
    theta = np.concatenate([KERNEL.theta, TERM.theta])

    def f(t):
        return fast_log_marginal_likelihood(
            KERNEL.clone_with_theta(t[:n]), X, y, 1e-10, False, None, blocks, TERM.with_theta(t[n:])
        )

    assert len(grad) == n + 3
    np.testing.assert_allclose(grad, _numeric_gradient(f, theta), rtol=1e-5, atol=1e-5)
    # the dense fallback (kernels outside the fast path) gives the same value and gradient
    v2, g2 = _dense_log_marginal_likelihood(KERNEL, X, y, 1e-10, True, blocks, TERM)
    assert v2 == pytest.approx(value, rel=1e-10)
    np.testing.assert_allclose(g2, grad, rtol=1e-7, atol=1e-8)


def test_zero_run_term_is_the_white_noise_likelihood():
    X, y, run, step = _rows()
    blocks = RunBlocks(run, step)
    zero = RunTerm(offset=0.0, drift=0.0, time_scale=10.0)
    white, g_white = fast_log_marginal_likelihood(KERNEL, X, y, 1e-10, True)
    value, grad = fast_log_marginal_likelihood(KERNEL, X, y, 1e-10, True, None, blocks, zero)
    assert value == white
    np.testing.assert_array_equal(grad[: KERNEL.n_dims], g_white)
    sk_value = GaussianProcessRegressor(KERNEL, optimizer=None).fit(X, y).log_marginal_likelihood()
    assert value == pytest.approx(sk_value, rel=1e-10)


def test_white_regressor_is_unchanged_by_the_option():
    X, y, run, step = _rows(d=2)
    a = FastGaussianProcessRegressor(KERNEL, normalize_y=True).fit(X, y)
    b = FastGaussianProcessRegressor(KERNEL, normalize_y=True, run_term=None).fit(X, y, run, step)
    assert str(a.kernel_) == str(b.kernel_)
    np.testing.assert_array_equal(a.predict(X[:7]), b.predict(X[:7]))
    assert b.new_run_variance == 0.0


def test_run_aware_regressor_predicts_new_runs_with_the_prior_variance():
    X, y, run, step = _rows()
    gp = FastGaussianProcessRegressor(KERNEL, normalize_y=True, run_term=RunTerm())
    gp.fit(X, y, run, step)
    term = gp.run_term_
    assert isinstance(term, RunTerm) and term != RunTerm()
    lo, hi = np.exp(RunTerm().bounds.T)
    assert np.all(term.theta >= np.log(lo) - 1e-9) and np.all(term.theta <= np.log(hi) + 1e-9)
    assert gp.new_run_variance == pytest.approx(term.new_run_variance * np.std(y) ** 2)
    # the posterior with the term, by hand: weights (K + K_run)^-1 y, the term only as variance
    yn = (y - y.mean()) / y.std()
    K = gp.kernel_(X) + RunBlocks(run, step).dense(term)
    K[np.diag_indices_from(K)] += gp.alpha
    Xt = np.random.default_rng(5).uniform(-2, 2, (9, 2))
    Kt = gp.kernel_(Xt, X)
    mean = Kt @ np.linalg.solve(K, yn)
    var = gp.kernel_.diag(Xt) - np.einsum("ij,ji->i", Kt, np.linalg.solve(K, Kt.T))
    m, s = gp.predict(Xt, return_std=True)
    np.testing.assert_allclose(m, mean * y.std() + y.mean(), rtol=1e-8)
    np.testing.assert_allclose(s**2, (var + term.new_run_variance) * y.std() ** 2, rtol=1e-7)
    # the value reported is the optimum with the term
    full = np.concatenate([gp.kernel_.theta, term.theta])
    assert gp.log_marginal_likelihood(full) == pytest.approx(gp.log_marginal_likelihood_value_)
    assert "_wheelgp_runs" not in pickle.loads(pickle.dumps(gp)).__dict__
    with pytest.raises(ValueError, match="runs and steps"):
        FastGaussianProcessRegressor(KERNEL, run_term=RunTerm()).fit(X, y)


def test_restarting_optimiser_leaves_the_run_term_unperturbed():
    X, y, run, step = _rows()
    mask = np.array([False, True, True, False])  # knows only the kernel's θ
    opt = RestartingLBFGS(restarts=2, seed=0, mask=mask, extra_starts=[KERNEL.theta])
    gp = FastGaussianProcessRegressor(KERNEL, optimizer=opt, normalize_y=True, run_term=RunTerm())
    gp.fit(X, y, run, step)
    assert gp.run_term_ is not None and np.isfinite(gp.log_marginal_likelihood_value_)


def test_white_noise_collapses_on_drifting_runs_and_the_run_term_recovers_the_drift():
    X, y, run, step = _drifting(0)
    Xt, yt, _, _ = _drifting(10)
    k = C(1.0) * RBF([1.0, 1.0]) + WhiteKernel(0.1)
    white = FastGaussianProcessRegressor(k).fit(X, y)
    aware = FastGaussianProcessRegressor(k, run_term=RunTerm()).fit(X, y, run, step)
    # white noise only: the run-level input's length scale falls far below the
    # spread between runs (the GP threads each run) and the noise takes little of the drift
    assert white.kernel_.k1.k2.length_scale[0] < 0.1
    assert white.kernel_.k2.noise_level < 0.1 * 0.49
    # run-aware: the drift variance (0.49) is recovered, the length scales are smooth,
    # and new runs are predicted better
    assert 0.3 < aware.run_term_.new_run_variance < 0.8
    assert aware.kernel_.k1.k2.length_scale.min() > 0.5

    def rmse(gp):
        return np.sqrt(np.mean((gp.predict(Xt) - yt) ** 2))

    assert rmse(aware) < 0.85 * rmse(white)


def test_run_term_for_names_the_noise_models():
    assert run_term_for("white") is None
    assert run_term_for("run") == RunTerm()
    with pytest.raises(ValueError, match="noise model"):
        run_term_for("blue")


# --------------------------------------------------------------------------- sparse
def test_block_bound_without_a_run_term_is_the_white_bound():
    X, y, run, step = _rows()
    blocks = RunBlocks(run, step)
    Z = X[:20]
    F, g, gZ = sgpr_bound(KERNEL, X, y, Z, 1e-8, True, True)
    F2, g2, gZ2 = sgpr_bound_runs(KERNEL, X, y, Z, blocks, None, 1e-8, True, True)
    assert F2 == pytest.approx(F, rel=1e-12)
    np.testing.assert_allclose(g2, g, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(gZ2, gZ, rtol=1e-9, atol=1e-9)


def test_block_bound_gradient_matches_finite_differences():
    X, y, run, step = _rows()
    blocks = RunBlocks(run, step)
    Z = X[:15].copy()
    kernel = C(1.1) * Matern([0.7, 1.3], nu=2.5) + WhiteKernel(0.05)
    F, g, gZ = sgpr_bound_runs(kernel, X, y, Z, blocks, TERM, 1e-6, True, True)
    n = kernel.n_dims
    theta = np.concatenate([kernel.theta, TERM.theta])

    def f(t, Zp=Z):
        return sgpr_bound_runs(
            kernel.clone_with_theta(t[:n]), X, y, Zp, blocks, TERM.with_theta(t[n:]), 1e-6
        )

    np.testing.assert_allclose(g, _numeric_gradient(f, theta), rtol=1e-5, atol=1e-5)
    for i, j in [(0, 0), (3, 1), (14, 0)]:
        E = np.zeros_like(Z)
        E[i, j] = 1e-5
        assert gZ[i, j] == pytest.approx(
            (f(theta, Z + E) - f(theta, Z - E)) / 2e-5, rel=1e-4, abs=1e-5
        )


def test_block_bound_with_every_row_inducing_is_the_exact_likelihood():
    X, y, run, step = _rows()
    blocks = RunBlocks(run, step)
    exact = fast_log_marginal_likelihood(KERNEL, X, y, 1e-10, False, None, blocks, TERM)
    bound = sgpr_bound_runs(KERNEL, X, y, X, blocks, TERM, 1e-10)
    assert bound == pytest.approx(exact, abs=1e-5)
    # and fewer inducing inputs give a lower bound
    assert sgpr_bound_runs(KERNEL, X, y, X[:10], blocks, TERM, 1e-10) < exact


def test_sparse_regressor_with_a_run_term_recovers_the_drift():
    X, y, run, step = _drifting(0)
    Xt, yt, _, _ = _drifting(10)
    k = C(1.0) * RBF([1.0, 1.0]) + WhiteKernel(0.1)
    gp = SparseGPRegressor(k, n_inducing=60, max_iter=100, run_term=RunTerm()).fit(X, y, run, step)
    assert 0.3 < gp.new_run_variance < 0.8
    m, s = gp.predict(Xt, return_std=True)
    z = np.abs(m - yt) / s
    assert 0.85 < np.mean(z < 1.96) <= 1.0
    white = SparseGPRegressor(k, n_inducing=60, max_iter=100).fit(X, y)
    assert white.run_term_ is None and white.new_run_variance == 0.0
    with pytest.raises(ValueError, match="runs and steps"):
        SparseGPRegressor(k, run_term=RunTerm()).fit(X, y)


# --------------------------------------------------------------------------- universal kriging
def _intercept_basis(X):
    return np.column_stack([np.ones(len(X)), X[:, 0]])


def test_restricted_likelihood_with_a_run_term_has_the_exact_gradient():
    from wheelgp.gp.kriging import restricted_log_likelihood

    X, y, run, step = _rows()
    blocks, H = RunBlocks(run, step), _intercept_basis(X)
    n = KERNEL.n_dims
    theta = np.concatenate([KERNEL.theta, TERM.theta])

    def f(t):
        kernel, term = KERNEL.clone_with_theta(t[:n]), TERM.with_theta(t[n:])
        return restricted_log_likelihood(kernel, X, y, H, 1e-10, False, None, blocks, term)

    value, grad = restricted_log_likelihood(KERNEL, X, y, H, 1e-10, True, None, blocks, TERM)
    assert value == pytest.approx(f(theta), rel=1e-12)
    assert len(grad) == n + 3
    np.testing.assert_allclose(grad, _numeric_gradient(f, theta), rtol=1e-5, atol=1e-5)
    # a zero term is the white-noise REML
    zero = RunTerm(offset=0.0, drift=0.0, time_scale=10.0)
    white = restricted_log_likelihood(KERNEL, X, y, H, 1e-10)
    assert restricted_log_likelihood(KERNEL, X, y, H, 1e-10, False, None, blocks, zero) == white


def test_run_aware_kriging_recovers_a_slope_that_white_noise_misses():
    """A GLS slope on a run-level input of drifting runs: white noise threads each run
    (a tiny length scale on that input) and puts the slope far from the truth; the run
    term recovers the drift's time scale and a slope whose interval covers the truth."""
    from wheelgp.gp.kriging import UniversalKrigingGPR

    X, y, run, step = _drifting(3)
    kernel = C(1.0) * RBF([1.0, 1.0]) + WhiteKernel(0.1)
    fits = {}
    for name, term in (("white", None), ("run", RunTerm())):
        gp = UniversalKrigingGPR(kernel, basis=_intercept_basis, run_term=term, normalize_y=True)
        fits[name] = gp.fit(X, y, runs=run, steps=step) if term else gp.fit(X, y)
    true_slope = 0.3 / np.std(y)  # normalize_y: target units per std of y
    run_gp, white_gp = fits["run"], fits["white"]
    assert 10.0 < run_gp.run_term_.time_scale < 40.0  # the drift's 20 steps
    for gp, covers in ((run_gp, True), (white_gp, False)):
        slope, std = gp.beta_[1], np.sqrt(gp.beta_cov_[1, 1])
        assert bool(abs(slope - true_slope) < 2 * std) is covers
    # the fitted REML includes the term: the likelihood at the fitted θ is the fit's value
    theta = np.concatenate([run_gp.kernel_.theta, run_gp.run_term_.theta])
    assert run_gp.log_marginal_likelihood(theta) == pytest.approx(
        run_gp.log_marginal_likelihood_value_, rel=1e-8
    )
    # a new run's prediction carries the term's prior variance
    _, std_run = run_gp.predict(X[:5], return_std=True)
    _, std_plain = super(UniversalKrigingGPR, run_gp).predict(X[:5], return_std=True)
    assert np.all(std_run >= std_plain)
