"""Peers of the GP models: what a user would fit instead of a GP.

* ``hgb``: gradient-boosted trees, sklearn's ``HistGradientBoostingRegressor``
  (seeded; early stopping on its own internal split of the training rows);
* ``linear``: ridge regression on standardised inputs.

Both are trained on the full training split (they are cheap) and, when
``peers.on_subsample`` is set, also on the GP's seeded training subsample
(``hgb_subsample``, ``linear_subsample``) for a comparison at equal size.

Neither gives a predictive distribution, yet NLPD and coverage need one. The
peers get the simplest honest one: a homoscedastic Gaussian
``N(f(x), s^2)`` with ``s`` the RMSE of the fitted model on the validation
split (held-out residuals: training residuals would make boosted trees look
far more certain than they are). The same validation rows play the role
they play for the GP's final model, so the comparison stays fair.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from sklearn.ensemble import HistGradientBoostingRegressor
from sklearn.linear_model import Ridge
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler

from wheelgp.evaluate.evaluate import TIMING_COLUMNS, json_ready, score_models
from wheelgp.evaluate.metrics import rmse
from wheelgp.evaluate.models import design_matrix, subsample_rows
from wheelgp.evaluate.settings import resolve_settings

#: Peer models, in table order.
PEER_MODELS = ("hgb", "linear", "hgb_subsample", "linear_subsample")


@dataclass
class FittedPeer:
    """A fitted peer regressor with its homoscedastic predictive std."""

    estimator: object
    residual_std: float
    n_train: int
    fit_seconds: float
    status: str = "ok"

    @property
    def ok(self) -> bool:
        return self.status == "ok"


def make_peer(name: str, settings: Mapping, random_state=0):
    """An unfitted peer estimator (``hgb`` or ``linear``) from the ``peers`` settings."""
    peers = settings["peers"]
    if name.startswith("hgb"):
        return HistGradientBoostingRegressor(
            max_iter=peers["hgb_max_iter"],
            learning_rate=peers["hgb_learning_rate"],
            max_leaf_nodes=peers["hgb_max_leaf_nodes"],
            early_stopping=peers["hgb_early_stopping"],
            random_state=random_state,
        )
    if name.startswith("linear"):
        return Pipeline([("scale", StandardScaler()), ("ridge", Ridge(alpha=peers["ridge_alpha"]))])
    raise ValueError(f"unknown peer {name!r} (known: {PEER_MODELS})")


def fit_peer(
    name: str,
    X_train: np.ndarray,
    y_train: np.ndarray,
    X_validation: np.ndarray,
    y_validation: np.ndarray,
    settings: Mapping,
    random_state=0,
) -> FittedPeer:
    """Fit one peer on the training rows; its std is its RMSE on the validation rows."""
    estimator = make_peer(name, settings, random_state)
    start = time.perf_counter()
    estimator.fit(X_train, y_train)
    seconds = time.perf_counter() - start
    residual_std = rmse(y_validation, estimator.predict(X_validation))
    return FittedPeer(estimator, max(residual_std, 1e-12), len(y_train), seconds)


def predict_peer(model: FittedPeer, X: np.ndarray, chunk: int = 0):
    """Mean and (constant) std of a peer; ``chunk`` is unused (peers predict cheaply)."""
    mean = model.estimator.predict(X)
    return mean, np.full(mean.shape, model.residual_std)


def evaluate_peers(
    train: pd.DataFrame,
    validation: pd.DataFrame,
    test: pd.DataFrame,
    feature_columns: Sequence[str],
    target: str,
    settings: Mapping | None = None,
    random_state=0,
) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """The peers of one dataset, scored on the test set like the GP models.

    Parameters and returns as :func:`wheelgp.evaluate.evaluate.evaluate_method`;
    the subsample (``*_subsample`` models) is the GP's, drawn with the same
    ``random_state`` and ``train_subsample``.
    """
    settings = resolve_settings(settings)
    X_train, y_train = design_matrix(train, feature_columns, target, "train")
    X_val, y_val = design_matrix(validation, feature_columns, target, "validation")
    rows = subsample_rows(len(y_train), settings["train_subsample"], random_state)
    names = list(PEER_MODELS if settings["peers"]["on_subsample"] else PEER_MODELS[:2])
    models = {}
    for name in names:
        X_fit, y_fit = (
            (X_train[rows], y_train[rows])
            if name.endswith("_subsample")
            else (
                X_train,
                y_train,
            )
        )
        models[name] = fit_peer(name, X_fit, y_fit, X_val, y_val, settings, random_state)

    X_test, y_test = design_matrix(test, feature_columns, target, "test")
    results, predict_seconds = score_models(
        models, X_test, y_test, settings["predict_chunk"], predict=predict_peer
    )
    timings = pd.DataFrame(
        {
            "model": names,
            "train_seconds": [models[m].fit_seconds for m in names],
            "fit_seconds": [models[m].fit_seconds for m in names],
            "predict_seconds": [predict_seconds[m] for m in names],
        },
        columns=list(TIMING_COLUMNS),
    )
    fitted = {
        "feature_columns": list(feature_columns),
        "target": target,
        "train_rows": int(len(y_train)),
        "train_subsample": int(len(rows)),
        "random_state": random_state,
        "models": {
            name: {
                "estimator": repr(models[name].estimator),
                "n_train": models[name].n_train,
                "residual_std": models[name].residual_std,
                **(
                    {"n_iter": int(models[name].estimator.n_iter_)}
                    if name.startswith("hgb")
                    else {}
                ),
            }
            for name in names
        },
    }
    return results, timings, json_ready(fitted)
