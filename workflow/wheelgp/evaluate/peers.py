"""Peers of the GP models: what a user would fit instead of a searched kernel.

Every peer gets the information the final GP gets: the training rows to fit
on and the validation runs to choose its settings on; none sees the test set.

* ``hgb``: gradient-boosted trees (sklearn ``HistGradientBoostingRegressor``,
  seeded). Early stopping monitors the loss on the *validation runs*
  (``fit(X, y, X_val=..., y_val=...)``): sklearn's own early stopping would
  hold out random rows of the training runs, which are near copies of their
  neighbours, so it would never stop. The tree settings are a small grid
  (``peers.hgb_grid``) chosen by validation RMSE, as the final GP's fit
  options are.
* ``linear``: ridge regression on standardised inputs, its ``alpha`` chosen
  from ``peers.ridge_alphas`` by validation RMSE.
* ``se_ard``: the plain GP a user would try first, ``C * RBF(ARD) + White``
  (one length scale per input), fitted by ML-II with
  ``peers.se_ard_restarts`` optimizer restarts on exactly the GP models'
  training subsample, with the same fitting protocol otherwise. With more
  training rows than ``sparse.exact_row_limit`` it is then refitted as a
  sparse GP on every training row, started from that fit, exactly as the
  basic, found and final GP models are (the exact fit stays as
  ``se_ard_exact``): every GP comparison is on the same rows.

``hgb`` and ``linear`` are trained on the full training split (they are
cheap) and, when ``peers.on_subsample`` is set, also on the GP's seeded
training subsample (``hgb_subsample``, ``linear_subsample``) for a
comparison at equal size.

Trees and ridge give no predictive distribution, yet NLPD and coverage need
one. They get the simplest honest one: a homoscedastic Gaussian
``N(f(x), s^2)`` with ``s`` the RMSE of the chosen model on the validation
split (held-out residuals: training residuals would make boosted trees look
far more certain than they are). Those validation rows also chose the
settings, so ``s`` is as slightly optimistic as the final GP's validation
score; the test coverage shows how much. ``se_ard`` uses its own GP
predictive standard deviation.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd
from sklearn.ensemble import HistGradientBoostingRegressor
from sklearn.linear_model import Ridge
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler

from wheelgp.evaluate.evaluate import (
    TIMING_COLUMNS,
    choose_sparse,
    json_ready,
    refit_sparse,
    score_models,
)
from wheelgp.evaluate.metrics import rmse
from wheelgp.evaluate.models import (
    basic_kernel,
    design_matrix,
    evaluation_protocol,
    run_ids,
    with_validation_variance,
)
from wheelgp.evaluate.peer_kinds import PEER_MODELS, PEERS
from wheelgp.evaluate.settings import beyond_exact_limit, resolve_settings
from wheelgp.gp.fit import FittedGP, fit_gp, predict_gp, subsample_rows
from wheelgp.gp.runs import RowRuns, take_rows


@dataclass
class FittedPeer:
    """A fitted peer regressor: its estimator, predictive std and how it was chosen.

    ``residual_std`` is the homoscedastic predictive std (the validation RMSE)
    of a non-GP peer; a GP peer (``estimator`` a ``FittedGP``) predicts its own.
    ``choice`` holds the chosen settings, ``trace`` one row per candidate.
    """

    estimator: object
    residual_std: float
    n_train: int
    fit_seconds: float
    status: str = "ok"
    choice: dict = field(default_factory=dict)
    trace: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def kind(self) -> str:
        """``exact``/``sparse`` for a GP peer (as its ``FittedGP``), ``peer`` otherwise."""
        return self.estimator.kind if isinstance(self.estimator, FittedGP) else "peer"

    @property
    def inducing(self) -> int | None:
        return self.estimator.inducing if isinstance(self.estimator, FittedGP) else None

    @property
    def noise(self) -> str | None:
        """A GP peer's residual model (``run``/``white``); None for the other peers."""
        return self.estimator.noise if isinstance(self.estimator, FittedGP) else None

    @property
    def white_noise(self) -> float | None:
        """A GP peer's fitted white noise over the target's variance; None for the others."""
        return self.estimator.white_noise if isinstance(self.estimator, FittedGP) else None


def hgb_candidates(peers: Mapping) -> list[dict]:
    """Every combination of the ``peers.hgb_grid`` lists, in grid order."""
    grid = peers["hgb_grid"]
    keys = sorted(grid)
    return [
        dict(zip(keys, values, strict=True))
        for values in itertools.product(*(grid[k] for k in keys))
    ]


def peer_family(name: str) -> str:
    """``hgb`` or ``linear``: the estimator behind a non-GP peer (:data:`PEERS`)."""
    kind = PEERS.get(name)
    if kind is None or kind.family == "gp":
        raise ValueError(f"unknown peer {name!r} (known: {PEER_MODELS})")
    return kind.family


def hgb_regressor(max_iter: int, random_state=0, **options):
    """The project's gradient-boosted trees: scikit-learn's
    ``HistGradientBoostingRegressor`` with ``max_iter`` iterations, seeded; ``options``
    (e.g. ``early_stopping``, ``n_iter_no_change``, the ``peers.hgb_grid`` point) as
    scikit-learn names them. The evaluation's peers (:func:`make_peer`), the
    multi-fidelity curve's trees and feature selection's run-wise CV all fit these."""
    return HistGradientBoostingRegressor(max_iter=max_iter, random_state=random_state, **options)


def make_peer(name: str, settings: Mapping, random_state=0, **options):
    """An unfitted ``hgb`` or ``linear`` estimator with the given grid ``options``."""
    peers = settings["peers"]
    if peer_family(name) == "hgb":
        return hgb_regressor(
            peers["hgb_max_iter"],
            random_state,
            early_stopping=True,
            n_iter_no_change=peers["hgb_n_iter_no_change"],
            **options,
        )
    return Pipeline([("scale", StandardScaler()), ("ridge", Ridge(**options))])


def fit_peer(
    name: str,
    X_train: np.ndarray,
    y_train: np.ndarray,
    X_validation: np.ndarray,
    y_validation: np.ndarray,
    settings: Mapping,
    random_state=0,
) -> FittedPeer:
    """Fit one non-GP peer, its settings chosen by validation RMSE; std = that RMSE.

    ``hgb*`` tries every point of ``peers.hgb_grid``, each early-stopped on
    the validation rows; ``linear*`` tries every ``peers.ridge_alphas``. Ties
    go to the earlier candidate.
    """
    peers = settings["peers"]
    hgb = peer_family(name) == "hgb"
    if hgb:
        candidates = hgb_candidates(peers)
    else:
        candidates = [{"alpha": float(a)} for a in peers["ridge_alphas"]]
    start = time.perf_counter()
    best, best_score, trace = None, np.inf, []
    for options in candidates:
        estimator = make_peer(name, settings, random_state, **options)
        if hgb:
            estimator.fit(X_train, y_train, X_val=X_validation, y_val=y_validation)
        else:
            estimator.fit(X_train, y_train)
        score = rmse(y_validation, estimator.predict(X_validation))
        row = {**options, "validation_rmse": score}
        if hgb:
            row["n_iter"] = int(estimator.n_iter_)
        trace.append(row)
        if score < best_score:
            best, best_score, choice = estimator, score, row
    seconds = time.perf_counter() - start
    return FittedPeer(
        best, max(best_score, 1e-12), len(y_train), seconds, choice=choice, trace=trace
    )


def fit_se_ard(
    X_train: np.ndarray,
    y_train: np.ndarray,
    X_validation: np.ndarray,
    y_validation: np.ndarray,
    settings: Mapping,
    random_state=0,
    noise_floor: float | None = None,
    runs: RowRuns | None = None,
) -> FittedPeer:
    """The plain SE-ARD GP ``C * RBF(ARD) + White``, with restarts, on the GP rows given.

    ``noise_floor``: a lower bound of its noise level (``FitConfig.noise_floor``);
    the evaluation's peer keeps the kernel's own (None), ``bench.gp_limits``
    varies it. Its residual model is the evaluation's ``noise`` (``runs``: the
    rows' runs and steps, needed with ``noise: run``).
    """
    config = replace(
        evaluation_protocol(settings),
        n_restarts=settings["peers"]["se_ard_restarts"],
        noise_floor=noise_floor,
    )
    kernel = basic_kernel(X_train.shape[1], ard=True)
    model = fit_gp(kernel, X_train, y_train, config, random_state, runs=runs)
    choice = {"config": config.to_dict()}
    if model.ok:
        mean, _ = predict_gp(model, X_validation, settings["predict_chunk"])
        choice["validation_rmse"] = rmse(y_validation, mean)
        choice.update(model.summary())
    return FittedPeer(
        model, float("nan"), len(y_train), model.fit_seconds, model.status, choice=choice
    )


def se_ard_on_all_rows(
    peer: FittedPeer,
    X_all: np.ndarray,
    y_all: np.ndarray,
    settings: Mapping,
    validation: tuple[np.ndarray, np.ndarray],
    random_state=0,
    runs: RowRuns | None = None,
    validation_runs=None,
) -> FittedPeer:
    """The SE-ARD peer refitted as a sparse GP on every training row, as the GP models are.

    The same rule as :func:`wheelgp.evaluate.evaluate.on_all_rows`: started
    from the exact fit on the GP rows (its hyperparameters and input scaler),
    so that "beats se_ard" compares models that saw the same rows; its sparse
    deployment (inducing inputs, iterations of the bound) is chosen on the
    ``validation`` rows ``(X, y)``, whose runs are ``validation_runs``, as the
    final model's is (:func:`~wheelgp.evaluate.evaluate.choose_sparse`).
    """
    start = peer.estimator
    if not peer.ok:
        return replace(peer, n_train=len(y_all))
    model = refit_sparse(start, X_all, y_all, settings, random_state, runs)
    model.info["start_seconds"] = start.fit_seconds
    model, trace = choose_sparse(
        start, model, X_all, y_all, *validation, settings, random_state, runs, validation_runs
    )
    choice = {**peer.choice, **model.summary()}
    if trace:
        choice["sparse_choice"] = trace
    seconds = model.info["start_seconds"] + model.fit_seconds  # a choice's refits included
    return FittedPeer(model, float("nan"), len(y_all), seconds, model.status, choice=choice)


def fit_se_ard_peer(
    X_train: np.ndarray,
    y_train: np.ndarray,
    X_validation: np.ndarray,
    y_validation: np.ndarray,
    gp_rows: np.ndarray,
    settings: Mapping,
    random_state=0,
    runs: RowRuns | None = None,
    validation_runs=None,
) -> dict[str, FittedPeer]:
    """The SE-ARD peer as the evaluation reports it, by the GP models' rule.

    Fitted exactly on the GP subsample ``gp_rows`` of the training rows
    (:func:`fit_se_ard`): ``{"se_ard": exact}``. With more training rows than
    ``sparse.exact_row_limit``, refitted as a sparse GP on every training row
    (:func:`se_ard_on_all_rows`) and the exact fit kept beside it:
    ``{"se_ard": sparse, "se_ard_exact": exact}``. The deployed ``se_ard`` gets the
    final models' validation variance
    (:func:`~wheelgp.evaluate.models.with_validation_variance`); ``se_ard_exact``
    stays the fit as it is.
    """
    exact = fit_se_ard(
        X_train[gp_rows],
        y_train[gp_rows],
        X_validation,
        y_validation,
        settings,
        random_state,
        runs=take_rows(runs, gp_rows),
    )
    validation = (X_validation, y_validation)
    if not beyond_exact_limit(len(y_train), settings):
        return {"se_ard": _with_validation_variance(exact, validation, settings)}
    sparse = se_ard_on_all_rows(
        exact, X_train, y_train, settings, validation, random_state, runs, validation_runs
    )
    return {
        "se_ard": _with_validation_variance(sparse, validation, settings),
        "se_ard_exact": exact,
    }


def _with_validation_variance(peer: FittedPeer, validation, settings: Mapping) -> FittedPeer:
    """A GP peer with :func:`~wheelgp.evaluate.models.with_validation_variance`."""
    model = with_validation_variance(peer.estimator, *validation, settings)
    if model is peer.estimator:
        return peer
    choice = {**peer.choice, "validation_variance": model.validation_variance}
    return replace(peer, estimator=model, choice=choice)


def predict_peer(model: FittedPeer, X: np.ndarray, chunk: int = 2000):
    """Mean and std of a peer: a GP peer's own, else a constant std (the validation RMSE)."""
    if isinstance(model.estimator, FittedGP):
        return predict_gp(model.estimator, X, chunk)
    mean = model.estimator.predict(X)
    return mean, np.full(mean.shape, model.residual_std)


def fit_peers(
    X_train: np.ndarray,
    y_train: np.ndarray,
    X_validation: np.ndarray,
    y_validation: np.ndarray,
    gp_rows: np.ndarray,
    settings: Mapping,
    random_state=0,
    runs: RowRuns | None = None,
    validation_runs=None,
) -> dict[str, FittedPeer]:
    """Fit every peer (no test set involved); ``gp_rows`` is the GP models' subsample,
    ``runs`` the training rows' runs and steps (the SE-ARD peer's run term),
    ``validation_runs`` the validation rows' runs (its sparse deployment's choice)."""
    on_subsample = settings["peers"]["on_subsample"]
    names = [n for n, kind in PEERS.items() if on_subsample or not kind.on_gp_rows]
    models = {}
    for name in names:
        if PEERS[name].family == "gp":  # on the GP rows, sparse on every row past the limit
            models.update(
                fit_se_ard_peer(
                    X_train,
                    y_train,
                    X_validation,
                    y_validation,
                    gp_rows,
                    settings,
                    random_state,
                    runs,
                    validation_runs,
                )
            )
            continue
        rows = gp_rows if PEERS[name].on_gp_rows else slice(None)
        models[name] = fit_peer(
            name, X_train[rows], y_train[rows], X_validation, y_validation, settings, random_state
        )
    return models


def evaluate_peers(
    train: pd.DataFrame,
    validation: pd.DataFrame,
    test: pd.DataFrame,
    feature_columns: Sequence[str],
    target: str,
    settings: Mapping | None = None,
    random_state=0,
    return_predictions: bool = False,
    return_models: bool = False,
):
    """The peers of one dataset, scored on the test set like the GP models.

    Parameters and returns as :func:`wheelgp.evaluate.evaluate.evaluate_method`;
    the subsample (``se_ard`` and the ``*_subsample`` models) is the GP's,
    drawn with the same ``random_state`` and ``train_subsample``, and the
    validation rows are the GP tuning's (every one).
    """
    settings = resolve_settings(settings)
    X_train, y_train = design_matrix(train, feature_columns, target, "train")
    X_val, y_val = design_matrix(validation, feature_columns, target, "validation")
    rows = subsample_rows(len(y_train), settings["train_subsample"], random_state)
    runs = RowRuns.from_frame(train)
    val_runs = run_ids(validation)
    models = fit_peers(X_train, y_train, X_val, y_val, rows, settings, random_state, runs, val_runs)
    names = list(models)

    # the test split is read here and nowhere else, after every fit is done
    X_test, y_test = design_matrix(test, feature_columns, target, "test")
    results, predict_seconds, predictions = score_models(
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
        "validation_rows": int(len(y_val)),
        "random_state": random_state,
        "models": {
            name: {
                "estimator": repr(
                    getattr(models[name].estimator, "pipeline", models[name].estimator)
                ),
                "n_train": models[name].n_train,
                "status": models[name].status,
                "residual_std": models[name].residual_std,
                "chosen": models[name].choice,
                "candidates": models[name].trace,
            }
            for name in names
        },
    }
    out = (results, timings, json_ready(fitted))
    if return_predictions:
        out += (predictions,)
    return (*out, models) if return_models else out
