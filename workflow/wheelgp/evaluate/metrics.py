"""Point and probabilistic regression metrics on a held-out set.

Every function takes the observed targets ``y`` of shape (n,) and the
predictive mean (and standard deviation) of shape (n,) and returns a float.
The probabilistic metrics treat the prediction as the Gaussian
``N(mean_i, std_i**2)`` of the *observed* target, i.e. ``std`` must include
the observation noise (what ``GaussianProcessRegressor.predict(...,
return_std=True)`` returns when the kernel has a ``WhiteKernel`` term).
"""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np

#: Two-sided coverage probability of the predictive interval that is checked.
INTERVAL_PROBABILITY = 0.95


def _as_arrays(*arrays):
    out = [np.asarray(a, dtype=float).ravel() for a in arrays]
    n = out[0].shape[0]
    for a in out[1:]:
        if a.shape[0] != n:
            raise ValueError(f"metrics: arrays of different lengths {[b.shape[0] for b in out]}")
    if n == 0:
        raise ValueError("metrics: no rows to score")
    return out


def rmse(y, mean) -> float:
    r"""Root mean squared error :math:`\sqrt{\frac1n\sum_i (y_i - \mu_i)^2}`."""
    y, mean = _as_arrays(y, mean)
    return float(np.sqrt(np.mean((y - mean) ** 2)))


def mae(y, mean) -> float:
    r"""Mean absolute error :math:`\frac1n\sum_i |y_i - \mu_i|`."""
    y, mean = _as_arrays(y, mean)
    return float(np.mean(np.abs(y - mean)))


def r2(y, mean) -> float:
    r"""Coefficient of determination :math:`1 - \sum_i (y_i-\mu_i)^2 / \sum_i (y_i-\bar y)^2`.

    NaN when ``y`` is constant (the ratio is undefined).
    """
    y, mean = _as_arrays(y, mean)
    total = np.sum((y - y.mean()) ** 2)
    if total == 0.0:
        return float("nan")
    return float(1.0 - np.sum((y - mean) ** 2) / total)


def nlpd(y, mean, std) -> float:
    r"""Mean Gaussian negative log predictive density.

    .. math::
        \mathrm{NLPD} = \frac1n \sum_i \left[\tfrac12 \ln(2\pi\sigma_i^2)
        + \frac{(y_i-\mu_i)^2}{2\sigma_i^2}\right]

    in nats; lower is better. It punishes both a wrong mean and an over- or
    under-confident ``std``, which RMSE cannot see.
    """
    y, mean, std = _as_arrays(y, mean, std)
    if np.any(~(std > 0)):
        raise ValueError("nlpd: every predictive std must be positive")
    return float(np.mean(-log_predictive_density(y, mean, std)))


def log_predictive_density(y, mean, std) -> np.ndarray:
    r"""Gaussian log predictive density of each row,
    :math:`-\tfrac12 \ln(2\pi\sigma_i^2) - (y_i-\mu_i)^2 / (2\sigma_i^2)`, in nats.

    The per-row term of :func:`nlpd` (its mean, negated) and of the by-run sums
    (:func:`wheelgp.evaluate.intervals.run_sums`); arrays of one shape, no checks.
    """
    var = np.asarray(std, dtype=float) ** 2
    error = np.asarray(y, dtype=float) - np.asarray(mean, dtype=float)
    return -0.5 * np.log(2.0 * math.pi * var) - 0.5 * error**2 / var


def coverage(y, mean, std, probability: float = INTERVAL_PROBABILITY) -> float:
    r"""Fraction of ``y`` inside the central ``probability`` predictive interval.

    The interval is :math:`\mu_i \pm z\,\sigma_i` with
    :math:`z = \Phi^{-1}((1+p)/2)` (1.95996 for :math:`p = 0.95`); a point on
    the boundary counts as inside. A calibrated model gives about ``p``.
    """
    y, mean, std = _as_arrays(y, mean, std)
    if not 0.0 < probability < 1.0:
        raise ValueError(f"coverage: probability must be in (0, 1), got {probability}")
    z = NormalDist().inv_cdf(0.5 + probability / 2.0)
    return float(np.mean(np.abs(y - mean) <= z * std))


#: Column names of :func:`regression_metrics`, in table order.
METRIC_COLUMNS = ("rmse", "mae", "r2", "nlpd", "coverage95")


def regression_metrics(y, mean, std) -> dict[str, float]:
    """All test-set metrics of one model: ``{rmse, mae, r2, nlpd, coverage95}``."""
    return {
        "rmse": rmse(y, mean),
        "mae": mae(y, mean),
        "r2": r2(y, mean),
        "nlpd": nlpd(y, mean, std),
        "coverage95": coverage(y, mean, std),
    }
