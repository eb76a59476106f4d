r"""Cross covariances K(X, Z) and their hyperparameter derivatives, from the registry.

:func:`cross_covariance` evaluates any kernel built from the base kernels
(sums, products, :class:`~wheelgp.kernels.OnDimension`) between two input
sets, with :math:`\partial K/\partial\theta_j` for every free hyperparameter
in sklearn's ``theta`` order and log space. sklearn gives the gradient only
for the square K(X, X); a sparse GP needs it for :math:`K_{nm}` and
:math:`K_{mm}` alike. The elementwise formulas are the registry's
(:mod:`wheelgp.kernels.registry`), the same ones the fast likelihood uses.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist
from sklearn.gaussian_process import kernels as sk

from wheelgp.kernels.on_dimension import OnDimension
from wheelgp.kernels.registry import (
    periodic_gradient,
    periodic_value,
    rational_quadratic_gradient,
    rational_quadratic_terms,
    spec_of,
)

__all__ = ["cross_covariance"]


def cross_covariance(kernel, X, Z=None, eval_gradient: bool = False):
    """K(X, Z) of ``kernel`` at its current hyperparameters, optionally with dK/dθ.

    Parameters
    ----------
    kernel : sklearn Kernel or KernelExpr
        built from the base kernels (an unfitted ``(ard)`` expression takes
        ``X.shape[1]`` length scales).
    X : array of shape (n, d)
    Z : array of shape (m, d), optional
        ``None`` means Z = X *and* the training covariance: only then does a
        ``White`` term add its noise to the diagonal (as sklearn's
        ``kernel(X)`` against ``kernel(X, X)``).
    eval_gradient : bool
        also return the derivatives with respect to ``kernel.theta``.

    Returns
    -------
    K : ndarray of shape (n, m)
    dK : ndarray of shape (n, m, n_theta), only if ``eval_gradient``
        in sklearn's theta order (log hyperparameters); fixed ones excluded.
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    same = Z is None
    Z = X if same else np.atleast_2d(np.asarray(Z, dtype=float))
    if X.shape[1] != Z.shape[1]:
        raise ValueError(f"X has {X.shape[1]} columns but Z has {Z.shape[1]}")
    if not isinstance(kernel, sk.Kernel):
        kernel = kernel.to_sklearn(X.shape[1])
    K, grads = _covariance(kernel, X, Z, same, eval_gradient)
    if not eval_gradient:
        return K
    dK = np.stack(grads, axis=2) if grads else np.empty((*K.shape, 0))
    return K, dK


def _free(kernel, name):
    bounds = getattr(kernel, name + "_bounds")
    return not (isinstance(bounds, str) and bounds == "fixed")


def _select(kernel, names, grads):
    """The derivatives of the free hyperparameters among ``names`` (theta order)."""
    return [g for name, g in zip(names, grads, strict=True) if _free(kernel, name)]


def _covariance(kernel, X, Z, same, grad):
    if isinstance(kernel, (sk.Sum, sk.Product)):
        K1, g1 = _covariance(kernel.k1, X, Z, same, grad)
        K2, g2 = _covariance(kernel.k2, X, Z, same, grad)
        if isinstance(kernel, sk.Sum):
            return K1 + K2, g1 + g2
        return K1 * K2, [g * K2 for g in g1] + [g * K1 for g in g2]
    if isinstance(kernel, OnDimension):
        d = [int(kernel.dim)]
        return _covariance(kernel.kernel, X[:, d], Z[:, d], same, grad)
    spec = spec_of(kernel)
    if spec is None:
        raise ValueError(f"{kernel!r} is not built from the base kernels")
    shape = (X.shape[0], Z.shape[0])
    family = spec.family
    if family == "stationary":
        ls = np.atleast_1d(np.asarray(kernel.length_scale, dtype=float))
        diff2 = (X[:, None, :] / ls - Z[None, :, :] / ls) ** 2
        s = diff2.sum(axis=2)
        r = np.sqrt(s)
        K, aux = spec.value(s, r)
        if not (grad and _free(kernel, "length_scale")):
            return K, []
        if ls.size > 1:
            phi = spec.weight(K, s, r, aux)
            return K, [phi * diff2[:, :, k] for k in range(ls.size)]
        return K, [spec.weight_times_s(K, s, r, aux)]
    if family == "rational_quadratic":
        alpha = float(kernel.alpha)
        s = cdist(X, Z, "sqeuclidean") / float(kernel.length_scale) ** 2
        K, log_base, s_over_base = rational_quadratic_terms(s, alpha)
        grads = rational_quadratic_gradient(K, log_base, s_over_base, alpha) if grad else []
        return K, _select(kernel, ("alpha", "length_scale"), grads) if grad else []
    if family == "periodic":
        ls, p = float(kernel.length_scale), float(kernel.periodicity)
        arg = (np.pi / p) * cdist(X, Z, "euclidean")
        sin = np.sin(arg)
        K = periodic_value(sin * sin, ls)
        if not grad:
            return K, []
        grads = periodic_gradient(K, sin * sin, arg * sin * np.cos(arg), ls)
        return K, _select(kernel, ("length_scale", "periodicity"), grads)
    if family == "dot_product":
        s0sq = float(kernel.sigma_0) ** 2
        K = X @ Z.T + s0sq
        return K, _select(kernel, ("sigma_0",), [np.full(shape, 2.0 * s0sq)]) if grad else []
    if family == "constant":
        c = float(kernel.constant_value)
        K = np.full(shape, c)
        return K, _select(kernel, ("constant_value",), [K.copy()]) if grad else []
    if family == "white":
        v = float(kernel.noise_level)
        K = v * np.eye(shape[0]) if same else np.zeros(shape)
        return K, _select(kernel, ("noise_level",), [K.copy()]) if grad else []
    raise ValueError(f"no covariance for kernel family {family!r}")  # pragma: no cover
