"""Fitting one search candidate: seeds, optimiser starts, the fit and its trace row.

A *candidate* is a kernel expression fitted by maximum marginal likelihood
(ML-II, L-BFGS-B) on the search's training rows, then scored: log marginal
likelihood, BIC, AIC (all on the normalised target, ``normalize_y=True``)
and RMSE and NLPD (negative log predictive density, noise included) on the
validation set in the target's own units. The fit itself
(jitter ladder, restarting optimiser) is :mod:`wheelgp.gp.fit`'s.
"""

from __future__ import annotations

import json
import math
import time
import warnings
import zlib
from dataclasses import dataclass, field

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from threadpoolctl import threadpool_limits

from wheelgp.evaluate.metrics import log_predictive_density, rmse
from wheelgp.gp import FastGaussianProcessRegressor, aic, bic
from wheelgp.gp.fit import RestartingLBFGS, fit_with_jitter
from wheelgp.kernels import KernelExpr
from wheelgp.search.starts import periodogram_peak


def candidate_seed(random_state: int, key: str, salt: str = "") -> int:
    """Seed of one candidate's restarts, from the search seed and the candidate itself,
    so results do not depend on evaluation order or on ``n_jobs``."""
    seq = np.random.SeedSequence([int(random_state), zlib.crc32((salt + key).encode())])
    return int(seq.generate_state(1)[0])


def new_parameter_mask(expr: KernelExpr, n_features: int) -> np.ndarray:
    """True for theta entries of base kernels without fitted values (``params is None``)."""
    mask = []
    for base in expr.bases():
        k = base.to_sklearn(n_features).n_dims
        mask.extend([base.params is None] * k)
    return np.asarray(mask, dtype=bool)


def periodogram_period(x, y) -> float | None:
    """Period (units of x) of the Lomb-Scargle periodogram's peak of y against x.

    Periodic kernels' likelihoods are multimodal in the period; one optimiser
    start at the periodogram's peak finds the right basin where random starts
    mostly do not. Periods searched: 1/50 of the range of x to the range
    (:func:`~wheelgp.search.starts.periodogram_peak`).
    """
    x = np.asarray(x, dtype=float)
    span = float(x.max() - x.min())
    if span <= 0 or len(x) < 8:
        return None
    return periodogram_peak(x, y, span / 50.0, span, 200)


def periodic_starts(expr: KernelExpr, X, y) -> dict[int, float]:
    """theta index -> log periodogram period, for each new one-input Periodic kernel."""
    out, i = {}, 0
    n_features = X.shape[1]
    for base in expr.bases():
        k = base.to_sklearn(n_features).n_dims
        if base.name == "Periodic" and base.params is None and "periodicity" not in base.bounds:
            column = base.dim if base.dim is not None else (0 if n_features == 1 else None)
            if column is not None:
                period = periodogram_period(X[:, column], y)
                if period is not None:
                    out[i + 1] = math.log(period)  # theta order: length_scale, periodicity
        i += k
    return out


@dataclass
class FitResult:
    expr: KernelExpr
    row: dict
    residuals: np.ndarray | None = None
    extra: dict = field(default_factory=dict)


def fit_candidate(
    expr: KernelExpr,
    X,
    y,
    X_val,
    y_val,
    *,
    restarts: int,
    seed: int,
    max_iter: int,
    jitter: list,
    blas_threads: int,
    optimize: bool = True,
    starts=(),
) -> FitResult:
    """Fit one candidate; never raises for numerical failure.

    Tries ``alpha`` = each of ``jitter`` in turn (a larger diagonal jitter rescues
    kernels whose K is numerically singular, e.g. a periodic kernel on several
    inputs), then records ``status="failed"`` with the error message.
    """
    t0 = time.perf_counter()
    n_features = X.shape[1]
    mask = new_parameter_mask(expr, n_features)
    period_starts = periodic_starts(expr, X, y) if optimize else {}
    # explicit starts (theta vectors in this expression's order), e.g. data-driven ones
    extra_starts = [np.asarray(t, dtype=float) for t in starts] if optimize else []
    k = int(expr.to_sklearn(n_features).n_dims)
    row = {
        "expression": str(expr),
        "n_hyperparameters": k,
        "log_marginal_likelihood": np.nan,
        "bic": np.nan,
        "aic": np.nan,
        "val_rmse": np.nan,
        "val_nlpd": np.nan,
        "n_train": len(y),
        "alpha": np.nan,
        "status": "failed",
        "message": "",
        "kernel_json": "",
    }

    def make(alpha):
        optimizer = (
            RestartingLBFGS(restarts, seed, mask, max_iter, period_starts, extra_starts)
            if optimize
            else None
        )
        return FastGaussianProcessRegressor(
            expr.to_sklearn(n_features), alpha=alpha, normalize_y=True, optimizer=optimizer
        )

    scored = {}

    def check(gpr):
        scored["lml"] = float(gpr.log_marginal_likelihood_value_)
        scored["pred"], scored["std"] = gpr.predict(X_val, return_std=True)
        if not (np.isfinite(scored["lml"]) and np.all(np.isfinite(scored["pred"]))):
            raise FloatingPointError("non-finite likelihood or prediction")

    with threadpool_limits(limits=int(blas_threads), user_api="blas"), warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        gpr, alpha, message = fit_with_jitter(make, X, y, jitter, check)
    row["message"] = message
    if gpr is None:
        row["fit_seconds"] = time.perf_counter() - t0
        return FitResult(expr, row, None)
    lml, pred = scored["lml"], scored["pred"]
    fitted = KernelExpr.from_sklearn(gpr.kernel_)
    residuals = y_val - pred
    val_lpd = log_predictive_density(y_val, pred, np.maximum(scored["std"], 1e-12))
    row.update(
        log_marginal_likelihood=lml,
        bic=bic(lml, k, len(y)),
        aic=aic(lml, k),
        val_rmse=rmse(y_val, pred),
        val_nlpd=float(np.mean(-val_lpd)),
        alpha=alpha,
        status="ok",
        kernel_json=json.dumps(fitted.to_json(), sort_keys=True),
    )
    # the fitted mean at the training rows (White's noise is not in k(X*, X)): the
    # residual a child kernel is to explain
    with threadpool_limits(limits=int(blas_threads), user_api="blas"):
        train_residuals = y - gpr.predict(X)
    row["fit_seconds"] = time.perf_counter() - t0
    # per validation row: its log predictive density (for paired comparisons of fits)
    extra = {"train_residuals": train_residuals, "val_lpd": val_lpd}
    return FitResult(fitted, row, residuals, extra)


def _fit_task(args):
    expr, data, kwargs = args
    X, y, X_val, y_val = data
    return fit_candidate(expr, X, y, X_val, y_val, **kwargs)
