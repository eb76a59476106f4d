"""Tree peers of the multi-fidelity GPs: gradient-boosted trees tuned on validation runs.

HGB's built-in early stopping holds out random *rows*, which leaks within a
run (151 correlated steps); here the number of boosting iterations and the
leaf count are chosen on the high-fidelity validation runs instead: one fit
per leaf count with ``max_iter`` iterations, every iteration scored on the
validation rows (``staged_predict``); the best (leaf count, iteration) pair
predicts. The peer's predictive distribution is the project's homoscedastic
one (:mod:`wheelgp.evaluate.peers`): ``N(f(x), s^2)`` with ``s`` its
validation RMSE.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Sequence

import numpy as np
from sklearn.ensemble import HistGradientBoostingRegressor
from threadpoolctl import threadpool_limits

from wheelgp.evaluate.peers import FittedPeer

#: Leaf counts tried and the learning rate of the tuned HGB.
HGB_LEAVES = (15, 31)
HGB_LEARNING_RATE = 0.1


class StagedHGB:
    """A fitted ``HistGradientBoostingRegressor`` that predicts with its first ``n_iter`` trees."""

    def __init__(self, estimator: HistGradientBoostingRegressor, n_iter: int):
        self.estimator, self.n_iter = estimator, int(n_iter)

    def predict(self, X: np.ndarray) -> np.ndarray:
        with threadpool_limits(limits=1):
            stages = self.estimator.staged_predict(X)
            return next(itertools.islice(stages, self.n_iter - 1, None))

    def __repr__(self) -> str:
        return f"StagedHGB({self.estimator!r}, n_iter={self.n_iter})"


def fit_tuned_hgb(
    X: np.ndarray,
    y: np.ndarray,
    X_validation: np.ndarray,
    y_validation: np.ndarray,
    random_state=0,
    max_iter: int = 200,
    max_leaf_nodes: Sequence[int] = HGB_LEAVES,
    learning_rate: float = HGB_LEARNING_RATE,
) -> FittedPeer:
    """HGB with leaf count and iterations chosen by validation RMSE (see module doc).

    One OpenMP thread: the stage's job has one core, and HGB's thread pool on a
    busy machine spins far longer than it computes.
    """
    start = time.perf_counter()
    best = (np.inf, None, None)
    with threadpool_limits(limits=1):
        for leaves in max_leaf_nodes:
            model = HistGradientBoostingRegressor(
                max_iter=max_iter,
                learning_rate=learning_rate,
                max_leaf_nodes=leaves,
                early_stopping=False,
                random_state=random_state,
            ).fit(X, y)
            for iteration, pred in enumerate(model.staged_predict(X_validation), start=1):
                score = float(np.sqrt(np.mean((y_validation - pred) ** 2)))
                if score < best[0]:
                    best = (score, model, iteration)
    score, model, iteration = best
    seconds = time.perf_counter() - start
    return FittedPeer(StagedHGB(model, iteration), max(score, 1e-12), len(y), seconds)
