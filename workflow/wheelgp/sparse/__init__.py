"""Sparse Gaussian-process regression (SGPR, Titsias 2009) for the project's kernels.

* :class:`SparseGPRegressor`: sklearn-style regressor (fit, predict with std);
* :func:`sgpr_bound`: the collapsed bound and its exact gradient;
* :func:`nystrom_residual`: the prior variance per row the inducing inputs leave out
  (where a fit's start noise lies below it, :class:`SparseGPRegressor` starts from it);
* :func:`initial_inducing`: seeded inducing inputs (greedy variance, k-means, random).

Nothing here forms an n×n matrix: memory is O(n m), time O(n m² + m³) per
bound evaluation.
"""

from wheelgp.sparse.inducing import INDUCING_INITS, initial_inducing
from wheelgp.sparse.sgpr import SparseGPRegressor, nystrom_residual, sgpr_bound

__all__ = [
    "INDUCING_INITS",
    "SparseGPRegressor",
    "initial_inducing",
    "nystrom_residual",
    "sgpr_bound",
]
