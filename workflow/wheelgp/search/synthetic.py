"""Data drawn from known kernels, to check that a search recovers the structure.

Used by the tests and by ``python -m wheelgp.bench.search --recovery``.
"""

from __future__ import annotations

import numpy as np

from wheelgp.kernels import Base, KernelExpr
from wheelgp.kernels.expr import _map_bases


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
    """Same structure (canonical form, hyperparameter values ignored).

    With one input (``n_features=1``) ``Periodic(d0)`` and ``Periodic`` are the same
    kernel, so dimension labels are dropped before comparing.
    """
    if found is None:
        return False

    def key(expr):
        expr = expr.unfitted()
        if n_features == 1:
            expr = _map_bases(expr, lambda b: Base(b.name, None, None, b.bounds, b.ard))
        return expr

    return key(found) == key(truth)
