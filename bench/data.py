"""Benchmark data: a simulated TerRA-like dataset split by run as the default study splits it."""

from __future__ import annotations

import numpy as np


def terra_design(runs: int, seed: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(X_train, y_train, X_test, y_test)`` of ``runs`` simulated TerRA-like runs.

    The default study's feature filter and 70/20/10 split by run; ``force_x`` is the target.
    """
    from bench.evaluate import study_splits
    from wheelgp.contract import TARGET
    from wheelgp.evaluate.models import design_matrix

    (train, _, test), features = study_splits("terra", runs, seed)
    X, y = design_matrix(train, features, TARGET, "train")
    Xt, yt = design_matrix(test, features, TARGET, "test")
    return X, y, Xt, yt
