"""Halving the interpolation points (thesis §3.5.1, Algorithm 1).

Each candidate ``Constant × B + White`` (B a base kernel on all inputs) is
fitted on the search's training rows and on a seeded random half of them.
It is *valid* when the half model's validation RMSE lies inside the
``confidence`` (80 %) bootstrap interval of the full model's validation
RMSE, the bootstrap resampling validation rows (percentile interval, the same
resamples for every candidate). Among valid candidates the lowest full-model
validation RMSE wins; when none is valid the lowest validation RMSE wins and
``info["fallback"]`` says so.

Where we differ from the printed Algorithm 1: its line 6 fits the "half"
model on the full data (``create_and_fit_model(X, y, kernel)``), which makes
the two scores identical; we fit it on the half, as §3.5.1 describes. The
thesis does not say how "is close" is decided beyond "within the 80 %
confidence interval"; docs/search.md fixes the bootstrap interval used here.
"""

from __future__ import annotations

import numpy as np

from wheelgp.evaluate.compare import percentile_interval
from wheelgp.search.settings import COMMON_SETTINGS, THESIS_METHOD_BASES
from wheelgp.search.terms import summand, with_white

DEFAULTS = {
    **COMMON_SETTINGS,
    "base_kernels": list(THESIS_METHOD_BASES),
    "confidence": 0.8,
    "n_bootstrap": 1000,
}


def bootstrap_rmse_interval(residuals, confidence, n_bootstrap, rng):
    """Percentile bootstrap interval of the RMSE of ``residuals`` (validation rows).

    Parameters
    ----------
    residuals : ndarray of shape (n_val,)
    confidence : float in (0, 1)
    n_bootstrap : int
    rng : numpy Generator, or an index array of shape (n_bootstrap, n_val)
        (pass the same resamples to compare candidates on equal terms).
    """
    r2 = np.asarray(residuals, dtype=float) ** 2
    idx = rng if isinstance(rng, np.ndarray) else rng.integers(0, len(r2), (n_bootstrap, len(r2)))
    rmse = np.sqrt(r2[idx].mean(axis=1))
    return percentile_interval(rmse, len(r2), confidence)


def halving_criterion(full_residuals, half_rmse, confidence=0.8, n_bootstrap=1000, rng=None):
    """``(valid, low, high)``: is ``half_rmse`` inside the full model's bootstrap interval?"""
    rng = np.random.default_rng(0) if rng is None else rng
    low, high = bootstrap_rmse_interval(full_residuals, confidence, n_bootstrap, rng)
    return bool(low <= half_rmse <= high), low, high


def run(data, settings, runner, random_state):
    candidates = [with_white([summand(b, None, data.n_features)]) for b in settings["base_kernels"]]
    rng = np.random.default_rng([random_state, 1])
    half = np.sort(rng.choice(data.n, size=data.n // 2, replace=False))
    boot = rng.integers(0, len(data.y_val), (int(settings["n_bootstrap"]), len(data.y_val)))

    full = runner.fit(candidates, step=0, record=False)
    halves = runner.fit(
        candidates, step=0, X=data.X[half], y=data.y[half], salt="half", record=False
    )
    best_valid, best_any = None, None
    for f, h in zip(full, halves, strict=True):
        row = dict(f.row)
        row["half_val_rmse"] = h.row["val_rmse"]
        row["half_status"] = h.row["status"]
        row["n_train_half"] = len(half)
        row["fit_seconds"] = f.row["fit_seconds"] + h.row["fit_seconds"]
        valid, low, high = False, np.nan, np.nan
        if f.row["status"] == "ok" and h.row["status"] == "ok":
            valid, low, high = halving_criterion(
                f.residuals, h.row["val_rmse"], settings["confidence"], None, boot
            )
        row.update(ci_low=low, ci_high=high, valid=valid)
        runner.record(row)
        runner.log(
            f"[halving]    half-data val_rmse={row['half_val_rmse']:.4g} "
            f"{100 * settings['confidence']:.0f}% CI=[{low:.4g}, {high:.4g}] "
            f"{'valid' if valid else 'not valid'}"
        )
        if f.row["status"] != "ok":
            continue
        key = (row["val_rmse"], row["candidate"])
        if best_any is None or key < best_any[0]:
            best_any = (key, f.expr)
        if valid and (best_valid is None or key < best_valid[0]):
            best_valid = (key, f.expr)
    info = {"criterion": "halving bootstrap CI", "n_train_half": int(len(half))}
    if best_valid is None:
        if best_any is None:
            return None, None, {**info, "fallback": "every candidate failed"}
        info["fallback"] = (
            "no candidate's half-data RMSE was inside the interval; chose the best validation RMSE"
        )
        best_valid = best_any
    return best_valid[0][1], best_valid[1], info
