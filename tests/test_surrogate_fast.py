"""The surrogate's fast prediction paths (wheelgp.surrogate.fast) against the formulas they
replace: the GEMM covariance, the variance factor, the one-row predictor and the fallbacks."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from sklearn.gaussian_process import kernels as sk
from threadpoolctl import threadpool_limits

from wheelgp.gp.fit import FitConfig, fit_gp, fit_sparse, predict_gp
from wheelgp.kernels.on_dimension import OnDimension
from wheelgp.sparse.covariance import cross_covariance
from wheelgp.surrogate.fast import (
    FACTOR_RTOL,
    RowPredictor,
    StationaryCovariance,
    _rank_u,
    factor_variance,
    stationary_parts,
    variance_factor,
)
from wheelgp.surrogate.posterior import (
    Posterior,
    export_posterior,
    latent_variance,
    mirrored_quantiles,
)

ARD = np.array([0.7, 1.9, 3.0])
STATIONARY = {
    "rbf-ard": sk.ConstantKernel(2.0) * sk.RBF(ARD) + sk.WhiteKernel(0.01),
    "m32-iso": sk.ConstantKernel(0.5) * sk.Matern(1.3, nu=1.5) + sk.WhiteKernel(0.1),
    "m32-ard": sk.Matern(ARD, nu=1.5) * sk.ConstantKernel(1.7) + sk.WhiteKernel(0.1),
    "m52-ard": sk.WhiteKernel(0.01) + sk.ConstantKernel(1.2) * sk.Matern(ARD, nu=2.5),
    "m52-alone": sk.Matern(0.9, nu=2.5),
}
OTHERS = {
    "sum of two": sk.RBF(1.0) + sk.Matern(1.0, nu=1.5),
    "product of two": sk.RBF(1.0) * sk.Matern(1.0, nu=1.5),
    "one input": sk.ConstantKernel() * OnDimension(sk.RBF(1.0), dim=1),
    "rational quadratic": sk.RationalQuadratic(1.0, 2.0),
    "linear": sk.DotProduct(1.0) + sk.WhiteKernel(0.1),
    "white only": sk.WhiteKernel(0.1),
    # exp(-r) has a kink at r = 0: near a stored input only the pipeline's own order of
    # operations for the squared distance gives its numbers (see fast._DISTANCE_SCALE)
    "matern 1/2": sk.ConstantKernel(0.5) * sk.Matern(1.3, nu=0.5),
}


@pytest.mark.parametrize("name", list(STATIONARY))
def test_gemm_covariance_equals_the_kernel(name):
    kernel = STATIONARY[name]
    rng = np.random.default_rng(0)
    Z = rng.normal(size=(40, 3))
    X = np.vstack([rng.normal(size=(60, 3)), Z[:5], Z[7:8] + 1e-9])  # on and near Z
    family, constant, length_scale = stationary_parts(kernel)
    K = StationaryCovariance(family, Z, length_scale).block(X) * constant
    want = cross_covariance(kernel, X, Z).K
    np.testing.assert_allclose(K, want, rtol=1e-12, atol=1e-14)
    assert np.all(np.isfinite(K)) and np.allclose(K[60 + np.arange(5), np.arange(5)], constant)


@pytest.mark.parametrize("name", list(OTHERS))
def test_other_kernels_keep_the_general_covariance(name):
    assert stationary_parts(OTHERS[name]) is None


@functools.cache
def fitted(kind, kernel_name, scaling="standard"):
    """A small GP fit (exact, or sparse on 25 inducing inputs) of a named kernel."""
    kernel = {**STATIONARY, **OTHERS}[kernel_name]
    rng = np.random.default_rng(0)
    X = rng.normal(size=(120, 3))
    X[:50, 2] = np.round(X[:50, 2])  # ties in the rank-Gauss quantiles
    y = np.sin(2 * X[:, 0]) + 0.3 * X[:, 1] * X[:, 2] + 0.05 * rng.normal(size=120)
    config = FitConfig(n_restarts=0, input_scaling=scaling)
    with threadpool_limits(1):
        model = fit_gp(kernel, X, y, config)
        if kind == "sparse":
            sparse = {"inducing": 25, "init": "greedy_variance", "optimize_inducing": False}
            sparse = {**sparse, "max_iter": 0, "jitter": 1e-6}
            model = fit_sparse(model.kernel_, X, y, config, sparse)
    assert model.ok, model.status
    return model, X


def reference(post, X):
    """Mean and std by the posterior's step functions (the solves, no fast path)."""
    from wheelgp.surrogate.posterior import noise_variance, predictive_mean, predictive_std

    Xs = post.scale(X)
    node = cross_covariance(post.kernel, Xs, post.inputs)
    mean = predictive_mean(node.K, post.weights, post.target_scaling)
    latent = latent_variance(post.kind, node.K, node.D, post.L, post.LB)
    return mean, predictive_std(latent, noise_variance(post.noise), post.target_scaling)


@pytest.mark.parametrize("kind", ["exact", "sparse"])
def test_variance_factor_is_a_triangular_factor_of_the_quadratic_form(kind):
    rng = np.random.default_rng(1)
    m = 30
    A = rng.normal(size=(m, m))
    L = np.linalg.cholesky(A @ A.T / m + np.eye(m))
    C = rng.normal(size=(m, 3 * m))
    LB = np.linalg.cholesky(np.eye(m) + C @ C.T / 0.1) if kind == "sparse" else None
    F, lower = variance_factor(kind, L, LB)
    assert np.array_equal(F, np.tril(F) if lower else np.triu(F))
    Kmm = L @ L.T
    M = np.linalg.inv(Kmm)
    if kind == "sparse":
        M -= np.linalg.inv(L @ LB @ LB.T @ L.T)
    np.testing.assert_allclose(F @ F.T, M, rtol=1e-10, atol=1e-12 * np.abs(M).max())
    K = rng.normal(size=(7, m))
    np.testing.assert_allclose(
        factor_variance(K.copy(), F, lower), np.einsum("ij,jk,ik->i", K, M, K), rtol=1e-10
    )


@pytest.mark.parametrize("kind", ["exact", "sparse"])
def test_the_posterior_takes_the_factor_where_it_agrees_with_the_solves(kind):
    """At the posterior's own inputs (the smallest variances); an ill-conditioned fit
    (these small fits have condition numbers up to 1e4) keeps the solves."""
    from wheelgp.surrogate.posterior import noise_variance, predictive_std

    for kernel in ("m52-ard", "rbf-ard"):
        model, _ = fitted(kind, kernel)
        post = Posterior(*export_posterior(model))
        F, lower = variance_factor(kind, post.L, post.LB)
        node = cross_covariance(post.kernel, post.inputs[:512], post.inputs)
        noise, scaling = noise_variance(post.noise), post.target_scaling
        want = predictive_std(
            latent_variance(kind, node.K, node.D, post.L, post.LB), noise, scaling
        )
        got = predictive_std(
            node.D - factor_variance(np.array(node.K, order="C"), F, lower), noise, scaling
        )
        agree = bool(np.all(np.abs(got - want) <= FACTOR_RTOL * want))
        assert (post.factor is not None) == agree


def test_a_singular_factor_is_refused():
    L = np.eye(4)
    assert variance_factor("sparse", L, np.eye(4)) is None  # I - LB^-T LB^-1 = 0


CASES = {
    "exact-m52-standard": ("exact", "m52-ard", "standard"),
    "sparse-m52-rank_gauss": ("sparse", "m52-ard", "rank_gauss"),
    "exact-rbf-rank_gauss": ("exact", "rbf-ard", "rank_gauss"),
    "sparse-rbf-standard": ("sparse", "rbf-ard", "standard"),
    "exact-m32-none": ("exact", "m32-ard", "none"),
    "sparse-m32-robust": ("sparse", "m32-iso", "robust"),
    "exact-m12-standard": ("exact", "matern 1/2", "standard"),
    "exact-linear-standard": ("exact", "linear", "standard"),
}


@pytest.fixture(scope="module", params=list(CASES))
def posterior(request):
    model, X = fitted(*CASES[request.param])
    rng = np.random.default_rng(2)
    new = np.vstack(
        [
            rng.normal(size=(300, 3)),
            X[:40],  # the training rows: tied quantiles hit exactly
            [[-50.0, 0.0, 0.0], [0.0, 50.0, -50.0], [np.median(X[:, 0]), 0.0, 1.0]],
        ]
    )
    return model, Posterior(*export_posterior(model)), new


def test_fast_predict_equals_the_formulas_and_the_fitted_model(posterior):
    model, post, X = posterior
    mean, std = post.predict(X, chunk=64)  # several blocks, a partial last one
    want_mean, want_std = reference(post, X)
    scale = np.abs(want_mean).max()
    np.testing.assert_allclose(mean, want_mean, rtol=1e-9, atol=1e-10 * scale)
    np.testing.assert_allclose(std, want_std, rtol=1e-9)
    # the fitted model itself, away from its training rows (on them a Matern 1/2 kernel
    # shows each library's own rounding of the distance, see fast._DISTANCE_SCALE)
    away = np.r_[0:300, len(X) - 3 : len(X)]
    fit_mean, fit_std = predict_gp(model, X[away])
    np.testing.assert_allclose(mean[away], fit_mean, rtol=1e-8, atol=1e-8 * scale)
    np.testing.assert_allclose(std[away], fit_std, rtol=1e-8)
    np.testing.assert_array_equal(post.predict(X, return_std=False), mean)


def test_without_the_fast_paths_predict_gives_the_same_numbers(posterior):
    _, post, X = posterior
    mean, std = post.predict(X)
    post_slow = Posterior(post.meta, post.arrays)
    post_slow._stationary, post_slow.factor = None, None
    slow_mean, slow_std = post_slow.predict(X)
    np.testing.assert_allclose(slow_mean, mean, rtol=1e-9, atol=1e-10 * np.abs(mean).max())
    np.testing.assert_allclose(slow_std, std, rtol=1e-9)


def test_one_row_predictor_equals_the_batch(posterior):
    """To 1e-10; at the training rows, where a sparse fit's variance is smallest (here up
    to 5e4 times below the prior: the rounding of k** - |q|^2 is amplified as much), 1e-9."""
    _, post, X = posterior
    away = np.r_[0:300, len(X) - 3 : len(X)]
    if stationary_parts(post.kernel) is None and "nu=0.5" in str(post.kernel):
        X = X[away]  # Matern 1/2: only away from the training rows (see fast._DISTANCE_SCALE)
    for variant in ("fast", "solves"):
        if variant == "solves":
            post = Posterior(post.meta, post.arrays)
            post.factor = None
        mean, std = post.predict(X)
        row = RowPredictor(post)
        got = np.array([row(x) for x in X.tolist()])
        np.testing.assert_allclose(got[:, 0], mean, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(got[:, 1], std, rtol=1e-9)
        np.testing.assert_allclose(got[away[:-3], 1], std[away[:-3]], rtol=1e-10)


def test_rank_score_of_one_value_is_numpys_on_knots_and_between():
    rng = np.random.default_rng(3)
    q = np.sort(np.concatenate([rng.integers(0, 5, 200).astype(float), rng.normal(size=80)]))
    ref = np.linspace(0, 1, len(q))
    (mq, mr) = mirrored_quantiles(q[:, None], ref)[0]
    x = np.concatenate([q[1:-1], rng.uniform(q[0] + 1e-6, q[-1] - 1e-6, 500)])
    want = 0.5 * (np.interp(x, q, ref) - np.interp(-x, mq, mr))
    got = np.array([_rank_u(v, q.tolist(), ref.tolist()) for v in x])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)
    assert not np.array_equal(np.interp(x, q, ref), want)  # the ties matter


@pytest.mark.parametrize("vector", [False, True])
def test_the_kernel_exponentials_equal_numpy_s_with_or_without_torch(monkeypatch, vector):
    """exp_in_place: numpy's exp below VECTOR_EXP_MIN elements or without PyTorch,
    torch's (to 1 ulp) on large blocks where it is installed; in place either way."""
    from wheelgp.surrogate import fast

    if vector:
        pytest.importorskip("torch")
    else:
        monkeypatch.setattr(fast, "_torch", lambda: None)
    rng = np.random.default_rng(0)
    for shape in [(1, 64), (64, fast.VECTOR_EXP_MIN // 64), (300, 256)]:
        a = -30 * rng.random(shape)
        expected = np.exp(a)
        out = fast.exp_in_place(a)
        assert out is a
        np.testing.assert_allclose(a, expected, rtol=4e-16, atol=0)
