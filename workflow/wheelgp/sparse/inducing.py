"""Inducing inputs chosen from the training rows, seeded.

* ``greedy_variance``: the pivoted-Cholesky selection of Burt et al. (2020):
  start from a seeded random row, then repeatedly add the row whose
  conditional prior variance given the rows chosen so far,
  :math:`k(x,x) - k_{xZ}K_{ZZ}^{-1}k_{Zx}`, is largest. It needs the kernel
  (its starting hyperparameters) and costs O(n m²); it stops early when every
  remaining row is explained to rounding (duplicated inputs).
* ``kmeans``: the centres of seeded k-means (one initialisation, k-means++).
* ``random``: a seeded random subset of the rows.
"""

from __future__ import annotations

import numpy as np

from wheelgp.sparse.covariance import cross_covariance

__all__ = ["INDUCING_INITS", "initial_inducing"]

#: The initialisations :func:`initial_inducing` knows.
INDUCING_INITS = ("greedy_variance", "kmeans", "random")


def greedy_variance(X, m, kernel, random_state=0, tol=1e-10):
    """Rows of X chosen by greedy conditional variance (pivoted Cholesky), shape (<= m, d)."""
    X = np.asarray(X, dtype=float)
    n = X.shape[0]
    m = min(m, n)
    diag = cross_covariance(kernel, X[:1], X[:1]).D
    var = np.full(n, float(diag)) if np.ndim(diag) == 0 else None
    if var is None:
        var = np.asarray(cross_covariance(kernel, X, X[:1]).D, dtype=float).copy()
    scale = float(np.max(var))
    rows = [int(np.random.default_rng(random_state).integers(n))]
    E = np.zeros((m, n))
    for j in range(m):
        i = rows[j]
        k = cross_covariance(kernel, X, X[i : i + 1]).K[:, 0]
        e = (k - E[:j, i] @ E[:j]) / np.sqrt(var[i])
        E[j] = e
        var -= e * e
        var[rows] = -np.inf
        if j + 1 == m:
            break
        nxt = int(np.argmax(var))
        if var[nxt] <= tol * scale:
            break
        rows.append(nxt)
    return X[np.sort(rows)]


def initial_inducing(X, m, method="greedy_variance", kernel=None, random_state=0):
    """m inducing inputs from the rows of X by ``method`` (see the module docstring)."""
    X = np.asarray(X, dtype=float)
    m = int(m)
    if m < 1:
        raise ValueError(f"sparse GP: the number of inducing points must be >= 1, got {m}")
    if m >= X.shape[0]:
        return X.copy()
    if method == "greedy_variance":
        if kernel is None:
            raise ValueError("sparse GP: greedy_variance needs the kernel")
        return greedy_variance(X, m, kernel, random_state)
    if method == "kmeans":
        from sklearn.cluster import KMeans

        km = KMeans(n_clusters=m, n_init=1, max_iter=50, random_state=random_state)
        return km.fit(X).cluster_centers_
    if method == "random":
        rng = np.random.default_rng(random_state)
        return X[np.sort(rng.choice(X.shape[0], size=m, replace=False))]
    raise ValueError(f"sparse GP: unknown inducing_init {method!r} (known: {INDUCING_INITS})")
