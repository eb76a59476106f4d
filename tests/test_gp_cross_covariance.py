"""cross_covariance: K(X, Z) and dK/dθ of any base-kernel expression, square or cross."""

import numpy as np
import pytest
from sklearn.gaussian_process import kernels as sk

from wheelgp.gp import cross_covariance
from wheelgp.kernels import REGISTRY, parse_kernel

EXPRESSIONS = [
    "Constant * RBF + White",
    "Constant * RBF(ard) + White",
    "Constant * Matern12(ard) + White",
    "Constant * Matern32 + Constant * Matern52(d1)",
    "RationalQuadratic + DotProduct(d2)",
    "Constant * Periodic(d0) * RBF(d1) + White",
    "Periodic",
]


def _data(seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(9, 3)), rng.normal(size=(5, 3))


def _kernel(text, seed=0):
    """The expression with non-default hyperparameters, so no derivative vanishes by symmetry."""
    kernel = parse_kernel(text).to_sklearn(3)
    theta = np.random.default_rng(seed).uniform(-0.7, 0.7, size=kernel.n_dims)
    return kernel.clone_with_theta(theta)


@pytest.mark.parametrize("text", EXPRESSIONS)
def test_cross_covariance_equals_sklearns_kernel_call(text):
    X, Z = _data()
    kernel = _kernel(text)
    np.testing.assert_allclose(cross_covariance(kernel, X, Z), kernel(X, Z), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(cross_covariance(kernel, X), kernel(X), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("text", EXPRESSIONS)
def test_cross_gradient_matches_finite_differences_in_log_space(text):
    X, Z = _data()
    kernel = _kernel(text)
    _, dK = cross_covariance(kernel, X, Z, eval_gradient=True)
    assert dK.shape == (len(X), len(Z), kernel.n_dims)
    h = 1e-6
    for j in range(kernel.n_dims):
        up, down = kernel.theta.copy(), kernel.theta.copy()
        up[j] += h
        down[j] -= h
        K_up, K_down = kernel.clone_with_theta(up)(X, Z), kernel.clone_with_theta(down)(X, Z)
        numeric = (K_up - K_down) / (2 * h)
        np.testing.assert_allclose(dK[:, :, j], numeric, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("text", EXPRESSIONS)
def test_square_gradient_equals_sklearns(text):
    X, _ = _data(1)
    kernel = _kernel(text, 1)
    K, dK = cross_covariance(kernel, X, eval_gradient=True)
    K_ref, dK_ref = kernel(X, eval_gradient=True)
    np.testing.assert_allclose(K, K_ref, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(dK, dK_ref, rtol=1e-9, atol=1e-12)


def test_fixed_hyperparameters_have_no_gradient_column():
    X, Z = _data()
    kernel = sk.ConstantKernel(2.0, "fixed") * sk.RBF(0.5) + sk.WhiteKernel(0.1, "fixed")
    _, dK = cross_covariance(kernel, X, Z, eval_gradient=True)
    assert dK.shape == (len(X), len(Z), 1)


def test_white_noise_is_only_on_the_training_diagonal():
    X, _ = _data()
    white = sk.WhiteKernel(0.3)
    np.testing.assert_array_equal(cross_covariance(white, X), 0.3 * np.eye(len(X)))
    np.testing.assert_array_equal(cross_covariance(white, X, X), np.zeros((len(X), len(X))))


def test_an_expression_is_accepted_as_well_as_an_sklearn_kernel():
    X, Z = _data()
    expr = parse_kernel("Constant * RBF(ard) + White")
    np.testing.assert_allclose(cross_covariance(expr, X, Z), expr.to_sklearn(3)(X, Z))


def test_a_kernel_outside_the_base_set_is_refused_by_name():
    X, Z = _data()
    with pytest.raises(ValueError, match="not built from the base kernels"):
        cross_covariance(sk.Matern(nu=0.7), X, Z)


@pytest.mark.parametrize("name", list(REGISTRY))
def test_every_registry_entry_builds_its_sklearn_kernel_and_is_recognised(name):
    spec = REGISTRY[name]
    kernel = spec.make(**spec.defaults)
    assert type(kernel) is spec.sklearn_class
    assert [h.name for h in kernel.hyperparameters] == list(spec.parameter_names)  # theta order
    assert parse_kernel(name).to_sklearn(3) == kernel.set_params(
        **{f"{h.name}_bounds": h.bounds for h in spec.hyperparameters}
    )
