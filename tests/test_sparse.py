"""The sparse GP (SGPR): bound, gradients, predictions, inducing inputs."""

import numpy as np
import pytest

from wheelgp.gp import FastGaussianProcessRegressor, fast_log_marginal_likelihood
from wheelgp.gp import cross_covariance as registry_cross
from wheelgp.kernels import parse_kernel
from wheelgp.sparse import (
    INDUCING_INITS,
    SparseGPRegressor,
    initial_inducing,
    nystrom_residual,
    sgpr_bound,
)
from wheelgp.sparse.covariance import cross_covariance

# every base kernel of the project, on all inputs, one input, ARD, in sums and products
KERNELS = [
    "Constant * RBF(ard) + White",
    "Constant * Matern12 + White",
    "Matern32(d1) * Constant + Matern52(ard) + White",
    "Constant * RationalQuadratic + Periodic(d0) * DotProduct(d2) + White",
    "Constant * Periodic(d1) + DotProduct + Constant * White",
]


def _data(n=40, d=3, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d))
    y = np.sin(2 * X[:, 0]) + 0.5 * X[:, 1] + 0.1 * rng.normal(size=n)
    return X, y, rng


def _kernel(text, rng, d=3):
    kernel = parse_kernel(text).to_sklearn(d)
    return kernel.clone_with_theta(rng.normal(scale=0.3, size=len(kernel.theta)))


def _fd(f, x, h=1e-6):
    x = np.asarray(x, dtype=float)
    out = np.zeros(x.shape)
    for i in np.ndindex(x.shape):
        e = np.zeros(x.shape)
        e[i] = h
        out[i] = (f(x + e) - f(x - e)) / (2 * h)
    return out


@pytest.mark.parametrize("text", KERNELS)
def test_cross_covariance_equals_sklearn_kernel_and_splits_off_the_noise(text):
    X, _, rng = _data()
    Z = rng.normal(size=(7, 3))
    kernel = _kernel(text, rng)
    node = cross_covariance(kernel, X, Z)
    np.testing.assert_allclose(node.K, kernel(X, Z), rtol=1e-12, atol=1e-12)
    # k(x, x) = noise-free variance + white noise
    np.testing.assert_allclose(node.D + node.N, kernel.diag(X), rtol=1e-12)


@pytest.mark.parametrize("text", KERNELS)
def test_contractions_equal_the_registry_cross_covariance_derivatives(text):
    # the sparse GP contracts the registry's derivatives instead of storing the n×m×θ tensor
    X, _, rng = _data()
    Z = rng.normal(size=(7, 3))
    kernel = _kernel(text, rng)
    K, dK = registry_cross(kernel, X, Z, eval_gradient=True)
    W = rng.normal(size=K.shape)
    node = cross_covariance(kernel, X, Z)
    np.testing.assert_allclose(node.K, K, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(node.grad(W, None, 0.0), np.einsum("ij,ijk->k", W, dK), rtol=1e-10)


@pytest.mark.parametrize("text", KERNELS)
def test_bound_gradient_matches_finite_differences(text):
    X, y, rng = _data()
    Z = rng.normal(size=(7, 3))
    kernel = _kernel(text, rng)
    _, grad = sgpr_bound(kernel, X, y, Z, eval_gradient=True)

    def bound(theta):
        return sgpr_bound(kernel.clone_with_theta(theta), X, y, Z)

    fd = _fd(bound, kernel.theta)
    np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-5 * np.abs(fd).max())


@pytest.mark.parametrize("text", KERNELS)
def test_inducing_gradient_matches_finite_differences(text):
    X, y, rng = _data()
    Z = rng.normal(size=(7, 3))
    kernel = _kernel(text, rng)
    _, _, grad_Z = sgpr_bound(kernel, X, y, Z, eval_gradient=True, inducing_gradient=True)
    fd = _fd(lambda Zp: sgpr_bound(kernel, X, y, Zp), Z)
    np.testing.assert_allclose(grad_Z, fd, rtol=1e-5, atol=1e-5 * np.abs(fd).max())


@pytest.mark.parametrize("text", KERNELS[:4])
def test_bound_is_the_exact_log_marginal_likelihood_when_inducing_points_are_the_inputs(text):
    X, y, rng = _data()
    kernel = _kernel(text, rng)
    bound, grad = sgpr_bound(kernel, X, y, X, jitter=1e-12, eval_gradient=True)
    lml, lml_grad = fast_log_marginal_likelihood(kernel, X, y, eval_gradient=True)
    assert bound == pytest.approx(lml, rel=1e-8)
    np.testing.assert_allclose(grad, lml_grad, rtol=1e-6, atol=1e-7)


def test_bound_lies_below_the_exact_log_marginal_likelihood_and_rises_with_m():
    X, y, rng = _data(n=60)
    kernel = _kernel("Constant * RBF(ard) + White", rng)
    lml = fast_log_marginal_likelihood(kernel, X, y)
    bounds = [sgpr_bound(kernel, X, y, X[:m]) for m in (5, 15, 40)]
    assert all(b < lml for b in bounds)
    assert bounds[0] < bounds[1] < bounds[2]


def test_predictions_equal_the_exact_gp_when_inducing_points_are_the_inputs():
    X, y, rng = _data(n=60)
    Xt = rng.normal(size=(20, 3))
    kernel = _kernel("Constant * RBF(ard) + DotProduct(d2) + White", rng)
    exact = FastGaussianProcessRegressor(kernel, normalize_y=True, optimizer=None).fit(X, y)
    sparse = SparseGPRegressor(kernel, n_inducing=60, max_iter=0, jitter=1e-12).fit(X, y)
    mean, std = exact.predict(Xt, return_std=True)
    sparse_mean, sparse_std = sparse.predict(Xt, return_std=True)
    np.testing.assert_allclose(sparse_mean, mean, atol=1e-8)
    # the std is that of an observation: the white noise is included
    np.testing.assert_allclose(sparse_std, std, atol=1e-8)
    assert sparse.log_marginal_likelihood_value_ == pytest.approx(
        exact.log_marginal_likelihood_value_, rel=1e-8
    )


def test_fitting_raises_the_bound_from_its_start():
    X, y, rng = _data(n=200)
    kernel = parse_kernel("Constant * RBF(ard) + White").to_sklearn(3)
    start = SparseGPRegressor(kernel, n_inducing=20, max_iter=0).fit(X, y)
    fitted = SparseGPRegressor(kernel, n_inducing=20, max_iter=30).fit(X, y)
    assert fitted.log_marginal_likelihood_value_ > start.log_marginal_likelihood_value_ + 10
    assert fitted.n_iter_ > 0
    # optimising the inducing inputs too can only raise it further from the same start
    moved = SparseGPRegressor(kernel, n_inducing=20, max_iter=30, optimize_inducing=True)
    moved.fit(X, y)
    assert moved.log_marginal_likelihood_value_ > fitted.log_marginal_likelihood_value_
    assert not np.allclose(moved.inducing_points_, fitted.inducing_points_)


def test_a_start_with_noise_below_the_nystrom_residual_does_not_leave_for_all_noise():
    # hyperparameters fitted exactly on a few rows, then every row and few inducing inputs:
    # the trace term dominates at the start's tiny noise; from there the optimiser's first
    # step used to end in the corner where every length scale and the noise sit at their
    # upper bounds (all noise, R^2 = 0), a plateau it did not leave
    rng = np.random.default_rng(1)
    X = rng.uniform(-3, 3, size=(3000, 3))
    y = np.sin(3 * X[:, 0]) * np.cos(2 * X[:, 1]) + 0.3 * X[:, 2] + 0.05 * rng.normal(size=3000)
    kernel = parse_kernel("Constant * RBF(ard) + White").to_sklearn(3)
    kernel = kernel.clone_with_theta(np.log([1.0, 0.4, 0.5, 3.0, 1e-4]))
    start = SparseGPRegressor(kernel, n_inducing=24, max_iter=0).fit(X, y)
    residual = nystrom_residual(kernel, X, start.inducing_points_)
    assert residual > 100 * 1e-4  # the situation: 24 points leave most of the signal out
    fitted = SparseGPRegressor(kernel, n_inducing=24, max_iter=50).fit(X, y)
    all_noise = -0.5 * len(y) * np.log(2 * np.pi * np.e)  # the corner's bound
    assert fitted.log_marginal_likelihood_value_ > all_noise + 0.1 * len(y)
    assert fitted.kernel_.k2.noise_level < 0.8  # the corner: 1, the variance of y
    explained = 1 - np.mean((fitted.predict(X) - y) ** 2) / np.var(y)
    assert explained > 0.3


def test_a_kernel_without_white_noise_is_a_clear_error():
    X, y, _ = _data()
    kernel = parse_kernel("Constant * RBF").to_sklearn(3)
    with pytest.raises(ValueError, match="WhiteKernel"):
        sgpr_bound(kernel, X, y, X[:5])


@pytest.mark.parametrize("method", INDUCING_INITS)
def test_inducing_inputs_are_seeded_and_distinct(method):
    X, _, rng = _data(n=300)
    kernel = parse_kernel("Constant * RBF(ard) + White").to_sklearn(3)
    Z = initial_inducing(X, 25, method, kernel, random_state=3)
    again = initial_inducing(X, 25, method, kernel, random_state=3)
    np.testing.assert_array_equal(Z, again)
    assert Z.shape == (25, 3)
    assert len(np.unique(Z, axis=0)) == 25


def test_greedy_variance_stops_at_the_distinct_rows_of_duplicated_inputs():
    X, _, _ = _data(n=10)
    kernel = parse_kernel("Constant * RBF + White").to_sklearn(3)
    Z = initial_inducing(np.repeat(X, 5, axis=0), 30, "greedy_variance", kernel)
    assert len(Z) == 10
    assert len(np.unique(Z, axis=0)) == 10


def test_greedy_variance_leaves_a_smaller_worst_case_prior_variance_than_random_rows():
    X, _, _ = _data(n=400)
    kernel = parse_kernel("RBF + White").to_sklearn(3)

    def worst_residual_variance(Z):
        Kxz = kernel(X, Z)
        explained = np.einsum("ij,ji->i", Kxz, np.linalg.solve(kernel.k1(Z), Kxz.T))
        return float(np.max(1.0 - explained))

    greedy = initial_inducing(X, 20, "greedy_variance", kernel)
    random = initial_inducing(X, 20, "random", kernel)
    assert worst_residual_variance(greedy) < 0.9 < worst_residual_variance(random)
