"""The fast log marginal likelihood equals sklearn's value and gradient."""

import numpy as np
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process import kernels as sk

from wheelgp.gp import (
    FastGaussianProcessRegressor,
    aic,
    bic,
    information_criteria,
    supports_fast_path,
)
from wheelgp.kernels import parse_kernel

KERNELS = [
    "Constant * RBF + White",
    "Constant * RBF(ard) + White",
    "Constant * Matern12(ard) + White",
    "Constant * Matern32 + White",
    "Constant * Matern52(ard) + White",
    "Constant * RationalQuadratic + White",
    "Constant * Periodic(d0) + White",
    "Constant * DotProduct + White",
    "Constant + White",
    "Constant * RBF(d0) * Periodic(d1) + Constant * DotProduct(d2) + White",
    "Constant * (RBF(d0) + Matern12(d1)) * DotProduct(d2) + White",
    "Constant * RBF + Constant * Matern52 + Constant * RationalQuadratic"
    " + Constant * Periodic(d1) + Constant * DotProduct + Constant + White",
    "White * RBF + Constant * White + RBF(d1)",
    "Constant * Periodic(d1) * RationalQuadratic(d0) * Matern52(ard) + White",
    "(Constant + White) * (Constant + White) + RBF",  # a product with no full part
]


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(120, 3))
    y = 5.0 + np.sin(X[:, 0]) + 0.3 * X[:, 1] + 0.1 * rng.normal(size=120)
    return X, y


@pytest.mark.parametrize("text", KERNELS)
def test_value_and_gradient_equal_sklearn(data, text):
    X, y = data
    kernel = parse_kernel(text).to_sklearn(n_features=3)
    assert supports_fast_path(kernel)
    theta = kernel.theta + np.random.default_rng(1).normal(scale=0.4, size=kernel.n_dims)
    ref = GaussianProcessRegressor(kernel, normalize_y=True, optimizer=None, alpha=1e-6).fit(X, y)
    fast = FastGaussianProcessRegressor(kernel, normalize_y=True, optimizer=None, alpha=1e-6)
    fast.fit(X, y)
    value_ref, grad_ref = ref.log_marginal_likelihood(theta, eval_gradient=True)
    value, grad = fast.log_marginal_likelihood(theta, eval_gradient=True)
    assert value == pytest.approx(value_ref, rel=1e-10)
    np.testing.assert_allclose(grad, grad_ref, rtol=1e-8, atol=1e-8 * np.abs(grad_ref).max())


def test_periodic_on_several_columns_equals_sklearn():
    """ExpSineSquared on the distance over two columns (their own code path); the second
    column is a multiple of the first, so that distance is one-dimensional and K valid."""
    from wheelgp.kernels import OnColumns

    rng = np.random.default_rng(2)
    x = rng.normal(size=80)
    X = np.column_stack([x, 0.5 * x, rng.normal(size=80)])
    y = np.sin(3 * x) + 0.1 * rng.normal(size=80)
    periodic = OnColumns(sk.ExpSineSquared(0.8, 1.7), (0, 1))
    kernel = sk.ConstantKernel() * periodic + sk.WhiteKernel(0.1)
    assert supports_fast_path(kernel)
    ref = GaussianProcessRegressor(kernel, optimizer=None, alpha=1e-6).fit(X, y)
    fast = FastGaussianProcessRegressor(kernel, optimizer=None, alpha=1e-6).fit(X, y)
    value_ref, grad_ref = ref.log_marginal_likelihood(kernel.theta, eval_gradient=True)
    value, grad = fast.log_marginal_likelihood(kernel.theta, eval_gradient=True)
    assert value == pytest.approx(value_ref, rel=1e-10)
    np.testing.assert_allclose(grad, grad_ref, rtol=1e-8, atol=1e-8 * np.abs(grad_ref).max())


def test_fixed_hyperparameters_are_left_out_of_the_gradient(data):
    X, y = data
    kernel = sk.ConstantKernel(2.0, "fixed") * sk.RBF([1.0, 2.0, 3.0]) + sk.WhiteKernel()
    ref = GaussianProcessRegressor(kernel, optimizer=None).fit(X, y)
    fast = FastGaussianProcessRegressor(kernel, optimizer=None).fit(X, y)
    value_ref, grad_ref = ref.log_marginal_likelihood(kernel.theta, eval_gradient=True)
    value, grad = fast.log_marginal_likelihood(kernel.theta, eval_gradient=True)
    assert grad.shape == (4,)
    assert value == pytest.approx(value_ref, rel=1e-12)
    np.testing.assert_allclose(grad, grad_ref, rtol=1e-9)


def test_fitted_model_matches_sklearn_fit(data):
    X, y = data
    X, y = X[:60], y[:60]
    kernel = sk.ConstantKernel() * sk.RBF(1.0) + sk.WhiteKernel()
    ref = GaussianProcessRegressor(kernel, normalize_y=True).fit(X, y)
    fast = FastGaussianProcessRegressor(kernel, normalize_y=True).fit(X, y)
    assert fast.log_marginal_likelihood_value_ == pytest.approx(
        ref.log_marginal_likelihood_value_, rel=1e-6
    )
    np.testing.assert_allclose(fast.predict(X[:5]), ref.predict(X[:5]), rtol=1e-4)


def test_not_positive_definite_gives_minus_infinity_like_sklearn(data):
    X, y = data
    X = np.vstack([X, X[:1]])  # a repeated point and no noise term: singular K
    y = np.append(y, y[0] + 1.0)
    kernel = sk.RBF(10.0)
    fast = FastGaussianProcessRegressor(kernel, optimizer=None, alpha=0.0)
    fast.kernel_ = kernel
    fast.X_train_, fast.y_train_, fast.alpha = X, y, 0.0
    value, grad = fast.log_marginal_likelihood(kernel.theta, eval_gradient=True)
    assert value == -np.inf and np.all(grad == 0)


def test_unsupported_kernel_falls_back_to_sklearn(data):
    X, y = data
    kernel = sk.Exponentiation(sk.RBF(), 2.0) + sk.WhiteKernel()
    assert not supports_fast_path(kernel)
    ref = GaussianProcessRegressor(kernel, optimizer=None).fit(X, y)
    fast = FastGaussianProcessRegressor(kernel, optimizer=None).fit(X, y)
    assert fast.log_marginal_likelihood(kernel.theta) == ref.log_marginal_likelihood(kernel.theta)


def test_bic_and_aic_follow_the_formulas_on_sklearn_likelihood(data):
    X, y = data
    kernel = sk.ConstantKernel(1.3) * sk.RBF(0.8) + sk.WhiteKernel(0.05)
    ref = GaussianProcessRegressor(kernel, normalize_y=True, optimizer=None).fit(X, y)
    lml, k, n = ref.log_marginal_likelihood_value_, ref.kernel_.n_dims, len(y)
    assert bic(lml, k, n) == pytest.approx(-2 * lml + 3 * np.log(120), rel=1e-14)
    assert aic(lml, k) == pytest.approx(-2 * lml + 6, rel=1e-14)
    assert information_criteria(lml, k, n) == {"bic": bic(lml, k, n), "aic": aic(lml, k)}
