"""Gaussian processes: the fast exact likelihood, cross covariances, and the one fitting module.

* :mod:`.likelihood`: :class:`FastGaussianProcessRegressor` (sklearn's GPR with
  a lean exact log marginal likelihood) and BIC/AIC;
* :mod:`.covariance`: :func:`cross_covariance`, K(X, Z) and its log-space
  hyperparameter derivatives for any kernel built from the base kernels;
* :mod:`.fit`: "fit a GP with this kernel on these rows": the seeded
  subsample, the jitter ladder, the restarting optimiser and the
  failure-tolerant fits of the search and of the evaluation.
"""

from wheelgp.gp.covariance import cross_covariance
from wheelgp.gp.fit import (
    DEFAULT_JITTER,
    FitConfig,
    FittedGP,
    RestartingLBFGS,
    fit_gp,
    fit_with_jitter,
    jitter_from,
    predict_gp,
    subsample_rows,
)
from wheelgp.gp.likelihood import (
    FastGaussianProcessRegressor,
    aic,
    bic,
    fast_log_marginal_likelihood,
    information_criteria,
    supports_fast_path,
)

__all__ = [
    "DEFAULT_JITTER",
    "FastGaussianProcessRegressor",
    "FitConfig",
    "FittedGP",
    "RestartingLBFGS",
    "aic",
    "bic",
    "cross_covariance",
    "fast_log_marginal_likelihood",
    "fit_gp",
    "fit_with_jitter",
    "information_criteria",
    "jitter_from",
    "predict_gp",
    "subsample_rows",
    "supports_fast_path",
]
