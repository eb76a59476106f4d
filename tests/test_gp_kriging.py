"""Universal kriging: the restricted likelihood, the GLS mean and its predictive variance."""

import numpy as np
import pytest
from sklearn.gaussian_process import kernels as sk

from wheelgp.gp.kriging import UniversalKrigingGPR, restricted_log_likelihood
from wheelgp.kernels import parse_kernel


def linear_basis(X):
    return np.column_stack([np.ones(len(X)), X[:, 0]])


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(60, 2))
    y = 3.0 + 2.0 * X[:, 0] + np.sin(2 * X[:, 1]) + 0.1 * rng.normal(size=60)
    return X, y


@pytest.mark.parametrize(
    "kernel",
    [
        parse_kernel("Constant * RBF(ard) + White").to_sklearn(2),
        parse_kernel("Constant * Matern52 + Constant * DotProduct + White").to_sklearn(2),
        sk.ConstantKernel(0.7) * sk.RBF(0.8) + sk.WhiteKernel(0.05),
    ],
    ids=["rbf_ard", "matern_dot", "sklearn"],
)
def test_restricted_likelihood_gradient_matches_finite_differences(data, kernel):
    X, y = data
    H = linear_basis(X)
    value, grad = restricted_log_likelihood(kernel, X, y, H, eval_gradient=True)
    step = 1e-6
    numeric = []
    for j in range(len(kernel.theta)):
        theta = kernel.theta.copy()
        theta[j] += step
        up = restricted_log_likelihood(kernel.clone_with_theta(theta), X, y, H)
        theta[j] -= 2 * step
        down = restricted_log_likelihood(kernel.clone_with_theta(theta), X, y, H)
        numeric.append((up - down) / (2 * step))
    assert np.isfinite(value)
    np.testing.assert_allclose(grad, numeric, rtol=1e-4, atol=1e-5)


def test_restricted_likelihood_is_that_of_the_contrasts(data):
    # REML = Gaussian log density of A^T y, A an orthonormal basis of null(H^T), up to
    # the constant 0.5 log|H^T H|
    X, y = data
    H = linear_basis(X)
    kernel = sk.ConstantKernel(1.3) * sk.RBF(0.9) + sk.WhiteKernel(0.1)
    K = kernel(X) + 1e-10 * np.eye(len(y))
    Q, _ = np.linalg.qr(H, mode="complete")
    A = Q[:, H.shape[1] :]
    C = A.T @ K @ A
    r = A.T @ y
    sign, logdet = np.linalg.slogdet(C)
    expected = -0.5 * (r @ np.linalg.solve(C, r) + logdet + len(r) * np.log(2 * np.pi))
    expected -= 0.5 * np.linalg.slogdet(H.T @ H)[1]
    assert restricted_log_likelihood(kernel, X, y, H) == pytest.approx(expected, rel=1e-8)


def test_white_noise_kernel_gives_the_least_squares_coefficients(data):
    X, y = data
    gp = UniversalKrigingGPR(sk.WhiteKernel(0.5), basis=linear_basis, optimizer=None).fit(X, y)
    ols, *_ = np.linalg.lstsq(linear_basis(X), y, rcond=None)
    np.testing.assert_allclose(gp.beta_, ols, rtol=1e-8)
    residual = y - linear_basis(X) @ ols
    np.testing.assert_allclose(
        gp.beta_cov_, 0.5 * np.linalg.inv(linear_basis(X).T @ linear_basis(X)), rtol=1e-8
    )
    # far from the data the mean is the regression line, not the kernel's zero
    Xt = np.array([[50.0, 0.0]])
    assert gp.predict(Xt)[0] == pytest.approx(ols[0] + 50.0 * ols[1])
    assert np.mean(residual) == pytest.approx(0.0, abs=1e-10)


def test_predictive_variance_includes_the_coefficients_uncertainty(data):
    X, y = data
    kernel = sk.ConstantKernel(1.0) * sk.RBF(1.0) + sk.WhiteKernel(0.01)
    gp = UniversalKrigingGPR(kernel, basis=linear_basis, normalize_y=True).fit(X, y)
    Xt = np.array([[8.0, 0.0], [0.0, 0.0]])
    mean, std = gp.predict(Xt, return_std=True)
    # brute force: the posterior of y* under the prior beta ~ N(0, c I), c large
    scale = np.std(y)
    yn = (y - np.mean(y)) / scale
    k = gp.kernel_
    c = 1e6
    H, h = linear_basis(X), linear_basis(Xt)
    K = k(X) + c * H @ H.T + 1e-10 * np.eye(len(y))
    Ks = k(Xt, X) + c * h @ H.T
    Kss = k(Xt) + c * h @ h.T
    brute_mean = Ks @ np.linalg.solve(K, yn) * scale + np.mean(y)
    brute_var = np.diag(Kss - Ks @ np.linalg.solve(K, Ks.T)) * scale**2
    np.testing.assert_allclose(mean, brute_mean, rtol=1e-5)
    np.testing.assert_allclose(std**2, brute_var, rtol=1e-3)
    # the extrapolated point's variance is dominated by the slope's uncertainty
    _, plain = super(UniversalKrigingGPR, gp).predict(Xt, return_std=True)
    assert std[0] > 2 * plain[0]
