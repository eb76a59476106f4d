"""The search's data: a seeded, transformed training subsample and the validation set.

The input transform is fitted on the subsample alone: ``standard`` (its mean
and standard deviation, the thesis's) or ``rank_gauss`` (each column through
its empirical CDF on the subsample to a standard normal,
:func:`wheelgp.gp.fit.make_scaler`), for heavy-tailed or sharply nonlinear
inputs such as slip near standstill. The validation rows go through the same
fitted transform.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wheelgp.gp.fit import make_scaler, subsample_rows

#: Input transforms a search may fit on its subsample (``auto`` chooses between them).
INPUT_TRANSFORMS = ("standard", "rank_gauss")


@dataclass
class SearchData:
    """Transformed training subsample and validation set.

    ``X`` is the training subsample through ``transform`` fitted on it (the
    chosen kernel's hyperparameters refer to these units); ``x_mean`` and
    ``x_scale`` are the subsample's raw mean and standard deviation (the
    standard transform's parameters). ``y`` stays in its own units and every
    GP uses ``normalize_y=True``.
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
    input_transform: str = "standard"
    #: the fitted transformer (``transform(X_raw)`` gives the search's units)
    transformer: object | None = None
    #: a label per validation row (its simulation run), or None: rows independent
    val_groups: np.ndarray | None = None

    @property
    def n(self) -> int:
        return len(self.y)

    @property
    def n_features(self) -> int:
        return self.X.shape[1]


def prepare_data(
    X_train,
    y_train,
    X_val,
    y_val,
    subsample: int,
    random_state: int,
    input_transform: str = "standard",
    val_groups=None,
) -> SearchData:
    """Check the arrays, draw the seeded subsample (:func:`wheelgp.gp.fit.subsample_rows`)
    and transform X by ``input_transform`` (one of :data:`INPUT_TRANSFORMS`) fitted on
    the subsample. ``val_groups``: a label per validation row (its run), or None."""
    if input_transform not in INPUT_TRANSFORMS:
        raise ValueError(
            f"unknown input_transform {input_transform!r}; known: {', '.join(INPUT_TRANSFORMS)}"
        )
    X_train = _as_2d(X_train, "X_train")
    X_val = _as_2d(X_val, "X_val")
    y_train = _as_1d(y_train, "y_train", len(X_train))
    y_val = _as_1d(y_val, "y_val", len(X_val))
    if X_train.shape[1] != X_val.shape[1]:
        raise ValueError(f"X_train has {X_train.shape[1]} columns but X_val has {X_val.shape[1]}")
    if val_groups is not None:
        val_groups = np.asarray(val_groups).ravel()
        if len(val_groups) != len(X_val):
            raise ValueError(f"val_groups has {len(val_groups)} labels for {len(X_val)} rows")
    n = len(X_train)
    rows = subsample_rows(n, int(subsample), random_state)
    X, y = X_train[rows], y_train[rows]
    mean = X.mean(axis=0)
    scale = X.std(axis=0)
    scale[scale == 0] = 1.0  # a constant column stays constant (zero) instead of NaN
    transformer = make_scaler(input_transform).fit(X)
    if input_transform == "standard":
        # the thesis's standardisation exactly (StandardScaler also maps std 0 to scale 1)
        Xt, X_val_t = (X - mean) / scale, (X_val - mean) / scale
    else:
        Xt, X_val_t = transformer.transform(X), transformer.transform(X_val)
    return SearchData(
        Xt,
        y,
        X_val_t,
        y_val,
        mean,
        scale,
        rows,
        n,
        random_state,
        input_transform,
        transformer,
        val_groups,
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
