"""Data drawn from known kernels, to check that a search recovers the structure.

Used by the tests and by ``python -m bench.search --recovery``.
"""

from __future__ import annotations

import numpy as np

from bench.equivalence import same_family
from wheelgp.kernels import Base, KernelExpr


def _c(value):
    return Base("Constant", params={"constant_value": value})


def _white(value):
    return Base("White", params={"noise_level": value})


#: Generating kernels (with values) and their number of inputs.
RECOVERY_CASES = {
    # a smooth effect of one input plus a linear trend in another
    "rbf_d0_plus_linear_d1": (
        _c(1.0) * Base("RBF", 0, {"length_scale": 0.6})
        + _c(0.5) * Base("DotProduct", 1, {"sigma_0": 0.1})
        + _white(0.01),
        2,
    ),
    # a locally periodic function of one input
    "periodic_times_rbf_1d": (
        _c(1.0)
        * Base("Periodic", 0, {"length_scale": 1.0, "periodicity": 0.6})
        * Base("RBF", 0, {"length_scale": 1.0})
        + _white(0.01),
        1,
    ),
    # periodic plus a linear trend, on all inputs (the greedy methods' search space)
    "periodic_plus_linear_1d": (
        _c(1.0) * Base("Periodic", None, {"length_scale": 1.0, "periodicity": 0.6})
        + _c(0.5) * Base("DotProduct", None, {"sigma_0": 0.1})
        + _white(0.01),
        1,
    ),
}


def _se(dim, ls):
    return Base("RBF", dim, {"length_scale": ls})


def _per(dim, ls, period):
    return Base("Periodic", dim, {"length_scale": ls, "periodicity": period})


def _lin(dim, sigma_0):
    return Base("DotProduct", dim, {"sigma_0": sigma_0})


#: The recovery benchmark's generating structures: (kernel with values, inputs).
#: One-input cases are series on an even grid of x in [0, 10]; the others have
#: inputs uniform on [-2, 2]^d. Noise variances 0.01-0.05 of a unit-scale signal.
BENCHMARK_CASES = {
    # smooth trend + locally periodic component + noise (a Mauna-Loa-like series)
    "trend_plus_per_x_se_1d": (
        _c(1.0) * _se(0, 3.0) + _c(0.5) * _per(0, 1.0, 1.0) * _se(0, 5.0) + _white(0.02),
        1,
    ),
    # seasonality growing with time: Linear × Periodic
    "linear_x_per_1d": (_c(0.01) * _lin(0, 0.5) * _per(0, 1.0, 1.5) + _white(0.02), 1),
    # rational quadratic (several length scales at once)
    "rq_1d": (
        _c(1.0) * Base("RationalQuadratic", 0, {"length_scale": 1.0, "alpha": 0.3}) + _white(0.02),
        1,
    ),
    # smooth wiggles on a linear trend
    "se_plus_linear_1d": (_c(1.0) * _se(0, 1.0) + _c(0.02) * _lin(0, 1.0) + _white(0.02), 1),
    # additive effects of inputs 0 and 2; inputs 1 and 3 irrelevant
    "se_d0_plus_se_d2_4d": (_c(1.0) * _se(0, 0.8) + _c(0.5) * _se(2, 1.2) + _white(0.02), 4),
    # a smooth effect of input 0 whose size grows linearly with input 1
    "se_d0_x_linear_d1_2d": (_c(0.5) * _se(0, 1.0) * _lin(1, 0.5) + _white(0.02), 2),
    # one smooth surface in inputs 0 and 1; inputs 2 and 3 irrelevant (length scale 1e4)
    "se_ard_two_irrelevant_4d": (
        _c(1.0) * Base("RBF", None, {"length_scale": [0.8, 1.5, 1e4, 1e4]}) + _white(0.02),
        4,
    ),
    # a cycle in input 2 of four
    "per_d2_of_4d": (_c(1.0) * _per(2, 1.0, 1.0) + _white(0.02), 4),
}


def benchmark_truth(name: str) -> KernelExpr:
    """The generating structure of ``BENCHMARK_CASES[name]`` (no values; ARD kept)."""
    return BENCHMARK_CASES[name][0].unfitted()


def sample_benchmark_case(name: str, n: int, seed: int) -> dict:
    """One draw of ``BENCHMARK_CASES[name]``, split for the recovery benchmark.

    ``n`` points (an even grid on [0, 10] for one input, uniform on [-2, 2]^d
    otherwise), one joint prior draw. The 10 % with the largest input 0 are the
    extrapolation rows; the rest is split at random into training (60 %),
    validation (20 %, which the search may use) and held-out (20 %, for the
    held-out log likelihood) rows. Returns a dict of arrays
    ``X_train, y_train, X_val, y_val, X_held, y_held, X_extra, y_extra`` and
    ``truth`` (the generating kernel with its values).
    """
    kernel_expr, d = BENCHMARK_CASES[name]
    rng = np.random.default_rng(seed)
    if d == 1:
        X = np.linspace(0.0, 10.0, n)[:, None]
    else:
        X = rng.uniform(-2.0, 2.0, size=(n, d))
    K = kernel_expr.to_sklearn(d)(X) + 1e-8 * np.eye(n)
    y = np.linalg.cholesky(K) @ rng.normal(size=n)
    order = np.argsort(X[:, 0], kind="stable")
    n_extra = max(1, n // 10)
    extra, rest = order[n - n_extra :], rng.permutation(order[: n - n_extra])
    n_val = n_held = len(rest) // 5
    val, held = np.sort(rest[:n_val]), np.sort(rest[n_val : n_val + n_held])
    train = np.sort(rest[n_val + n_held :])
    out = {"truth": kernel_expr}
    for label, rows in (("train", train), ("val", val), ("held", held), ("extra", extra)):
        out[f"X_{label}"], out[f"y_{label}"] = X[rows], y[rows]
    return out


def sample_case(name: str, n: int, seed: int):
    """Inputs and a GP prior draw for ``RECOVERY_CASES[name]``.

    Returns ``(X_train, y_train, X_val, y_val, truth)``: inputs uniform on
    [-2, 2]^d (n training + n//2 validation rows, one joint draw) and the
    generating structure as a KernelExpr (without values).
    """
    truth, d = RECOVERY_CASES[name]
    kernel = truth.to_sklearn(d)
    rng = np.random.default_rng(seed)
    n_val = max(n // 2, 10)
    X = rng.uniform(-2.0, 2.0, size=(n + n_val, d))
    K = kernel(X) + 1e-8 * np.eye(len(X))
    y = np.linalg.cholesky(K) @ rng.normal(size=len(X))
    return X[:n], y[:n], X[n:], y[n:], truth.unfitted()


def recovered(found: KernelExpr, truth: KernelExpr, n_features: int | None = None) -> bool:
    """Same kernel family (:func:`bench.equivalence.same_family`).

    Hyperparameter values matter only where they change the family: an ARD length
    scale past the irrelevance threshold, or an RQ alpha or a period at its upper
    bound. With one input (``n_features=1``)
    ``Periodic(d0)`` and ``Periodic`` are the same kernel.
    """
    if found is None:
        return False
    return same_family(found, truth, n_features)
