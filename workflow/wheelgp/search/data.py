"""The search's data: a seeded, standardised training subsample and the validation set."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wheelgp.gp.fit import subsample_rows


@dataclass
class SearchData:
    """Standardised training subsample and validation set.

    ``X`` is standardised with the mean and standard deviation of the training
    subsample (the chosen kernel's hyperparameters refer to these units);
    ``y`` stays in its own units and every GP uses ``normalize_y=True``.
    """

    X: np.ndarray
    y: np.ndarray
    X_val: np.ndarray
    y_val: np.ndarray
    x_mean: np.ndarray
    x_scale: np.ndarray
    rows: np.ndarray  # indices of the subsample in the given training set
    n_train_given: int
    seed: int

    @property
    def n(self) -> int:
        return len(self.y)

    @property
    def n_features(self) -> int:
        return self.X.shape[1]


def prepare_data(X_train, y_train, X_val, y_val, subsample: int, random_state: int) -> SearchData:
    """Check the arrays, draw the seeded subsample (:func:`wheelgp.gp.fit.subsample_rows`)
    and standardise X with the subsample's mean and standard deviation."""
    X_train = _as_2d(X_train, "X_train")
    X_val = _as_2d(X_val, "X_val")
    y_train = _as_1d(y_train, "y_train", len(X_train))
    y_val = _as_1d(y_val, "y_val", len(X_val))
    if X_train.shape[1] != X_val.shape[1]:
        raise ValueError(f"X_train has {X_train.shape[1]} columns but X_val has {X_val.shape[1]}")
    n = len(X_train)
    rows = subsample_rows(n, int(subsample), random_state)
    X, y = X_train[rows], y_train[rows]
    mean = X.mean(axis=0)
    scale = X.std(axis=0)
    scale[scale == 0] = 1.0  # a constant column stays constant (zero) instead of NaN
    return SearchData(
        (X - mean) / scale, y, (X_val - mean) / scale, y_val, mean, scale, rows, n, random_state
    )


def _as_2d(X, name):
    X = np.asarray(X, dtype=float)
    if X.ndim == 1:
        X = X[:, None]
    if X.ndim != 2 or len(X) == 0:
        raise ValueError(f"{name} must be a non-empty 2-D array, got shape {X.shape}")
    if not np.all(np.isfinite(X)):
        bad = np.argwhere(~np.isfinite(X))[0]
        raise ValueError(f"{name} row {bad[0]} column {bad[1]} is not finite")
    return X


def _as_1d(y, name, n):
    y = np.asarray(y, dtype=float).ravel()
    if len(y) != n:
        raise ValueError(f"{name} has {len(y)} values for {n} rows")
    if not np.all(np.isfinite(y)):
        raise ValueError(f"{name} row {int(np.argmax(~np.isfinite(y)))} is not finite")
    return y
