"""Sparse Gaussian-process regression (SGPR, Titsias 2009) for the project's kernels.

* :class:`SparseGPRegressor`: sklearn-style regressor (fit, predict with std);
* :func:`sgpr_bound`: the collapsed bound and its exact gradient;
* :func:`initial_inducing`: seeded inducing inputs (greedy variance, k-means, random).

Nothing here forms an n×n matrix: memory is O(n m), time O(n m² + m³) per
bound evaluation.
"""

from wheelgp.sparse.inducing import INDUCING_INITS, initial_inducing
from wheelgp.sparse.sgpr import SparseGPRegressor, sgpr_bound

__all__ = ["INDUCING_INITS", "SparseGPRegressor", "initial_inducing", "sgpr_bound"]
