"""Evaluation of one kernel-search method: basic, found and final models on the test set.

The thesis's three models (section 3.7), fitted by one protocol
(:mod:`wheelgp.evaluate.models`) on the same seeded training subsample:

* ``basic``: ``C * RBF + White`` by maximum marginal likelihood, the kernel a
  user would write without a search;
* ``found``: the method's kernel, fitted the same way, nothing tuned;
* ``final``: the method's kernel with its fit options chosen on the
  validation split (:func:`~wheelgp.evaluate.models.tune_final`).

All three are fitted by :func:`fit_models`, which has no test-set argument;
:func:`evaluate_method` reads the test rows only afterwards, to score them.
Result values and timings come back in separate tables so that a rerun
gives an equal result table.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np
import pandas as pd

from wheelgp.evaluate.metrics import METRIC_COLUMNS, regression_metrics
from wheelgp.evaluate.models import (
    FittedGP,
    as_sklearn_kernel,
    basic_kernel,
    design_matrix,
    evaluation_protocol,
    fit_gp,
    fit_sparse,
    predict_gp,
    subsample_rows,
    tune_final,
)
from wheelgp.evaluate.settings import beyond_exact_limit, resolve_settings
from wheelgp.gp.fit import jitter_from

#: The three GP models of every method, in table order.
GP_MODELS = ("basic", "found", "final")
#: Columns of the result table of :func:`evaluate_method` / ``evaluate_peers``
#: (``model_kind``: ``exact``/``sparse`` for a GP, ``peer`` otherwise; ``inducing``: m of a
#: sparse GP).
RESULT_COLUMNS = ("model", "model_kind", "inducing", "status", "n_train", "n_test", *METRIC_COLUMNS)
#: Columns of the timing table.
TIMING_COLUMNS = ("model", "train_seconds", "fit_seconds", "predict_seconds")


def json_ready(value):
    """``value`` with NaN/inf floats as ``None`` and numpy scalars as Python ones."""
    if isinstance(value, Mapping):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def fit_models(
    kernel,
    X_train: np.ndarray,
    y_train: np.ndarray,
    X_validation: np.ndarray,
    y_validation: np.ndarray,
    settings: Mapping,
    random_state=0,
    alpha: float | None = None,
    input_scaling: str = "standard",
) -> tuple[dict[str, FittedGP], pd.DataFrame]:
    """Fit the basic, found and final GP models (no test set involved).

    Parameters
    ----------
    kernel : sklearn kernel or KernelExpr
        the method's kernel; its hyperparameters are the starting point.
    X_train, y_train : arrays of shape (n, d), (n,)
        the training rows to fit on (already subsampled).
    X_validation, y_validation : arrays of shape (m, d), (m,)
        the rows the final model's tuning is chosen on.
    settings : resolved evaluation settings.
    random_state : int
    alpha : float, optional
        the diagonal jitter the search needed for this kernel: the first rung
        of the found and final models' jitter ladder (``None``: the whole ladder).
    input_scaling : str
        the input transform the search fitted its kernel under (``kernel.json``'s
        ``input_transform``): the found model's, and the first tuning candidate's,
        input scaling, so the kernel's length scales mean what they meant in the
        search. The basic model keeps the standard scaling.

    Returns
    -------
    models : dict ``{"basic", "found", "final"} -> FittedGP``
    tuning_trace : DataFrame, one row per tuning candidate.
    """
    found_kernel = as_sklearn_kernel(kernel, X_train.shape[1])
    basic = fit_gp(
        basic_kernel(X_train.shape[1], ard=settings["basic_ard"]),
        X_train,
        y_train,
        evaluation_protocol(settings),
        random_state,
    )
    jitter = jitter_from(alpha)
    protocol = evaluation_protocol(settings, input_scaling)
    found = fit_gp(found_kernel, X_train, y_train, protocol, random_state, jitter)
    final, trace = tune_final(
        found_kernel,
        X_train,
        y_train,
        X_validation,
        y_validation,
        settings,
        random_state,
        known_fits={protocol: found},
        jitter=jitter,
        protocol=protocol,
    )
    return {"basic": basic, "found": found, "final": final}, trace


def refit_sparse(
    start: FittedGP, X_all: np.ndarray, y_all: np.ndarray, settings: Mapping, random_state=0
) -> FittedGP:
    """``start`` (an exact fit) refitted as a sparse GP on every row of (X_all, y_all).

    Its hyperparameters, bounds and fit options are the start; so is its input
    scaler, because its length scales were fitted on those inputs.
    """
    scaler = copy.deepcopy(start.pipeline[0])
    return fit_sparse(
        start.kernel_, X_all, y_all, start.config, settings["sparse"], random_state, scaler
    )


def on_all_rows(
    models: Mapping[str, FittedGP],
    X_all: np.ndarray,
    y_all: np.ndarray,
    settings: Mapping,
    random_state=0,
) -> dict[str, FittedGP]:
    """The one place that chooses the model kind: exact on the subsample, or sparse on all rows.

    With at most ``sparse.exact_row_limit`` training rows (or no limit) the
    exact models are the result. With more, each of basic, found and final is
    refitted as a sparse GP on every training row, started from its exact fit
    (:func:`~wheelgp.evaluate.models.fit_sparse`; a final model that is the
    found fit reuses the found model's sparse fit), and the exact fits stay
    as ``basic_exact``, ``found_exact``, ``final_exact`` for the comparison.
    No test set is involved.
    """
    if not beyond_exact_limit(len(y_all), settings):
        return dict(models)
    sparse: dict[str, FittedGP] = {}
    for name in GP_MODELS:
        start = models[name]
        same = [
            o for o in sparse if start.pipeline is not None and models[o].pipeline is start.pipeline
        ]
        if same:
            sparse[name] = replace(sparse[same[0]], info=dict(sparse[same[0]].info))
        elif start.ok:
            sparse[name] = refit_sparse(start, X_all, y_all, settings, random_state)
        else:
            m = min(settings["sparse"]["inducing"], len(y_all))
            sparse[name] = FittedGP(
                None, start.config, len(y_all), 0.0, status=start.status, kind="sparse", inducing=m
            )
        # the start is part of the cost of the sparse model
        sparse[name].info["start_seconds"] = models[name].info.get(
            "tuning_seconds", models[name].fit_seconds
        )
    return {**sparse, **{f"{name}_exact": models[name] for name in GP_MODELS}}


def score_models(
    models: Mapping[str, object],
    X_test: np.ndarray,
    y_test: np.ndarray,
    predict_chunk: int,
    predict=None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Score fitted models on the test rows: (results, prediction seconds, predictions).

    ``predict(model, X, chunk) -> (mean, std)`` defaults to :func:`predict_gp`;
    a model whose fit failed gets NaN metrics, NaN predictions and its
    failure as status. ``predictions`` maps each model to its ``(mean, std)``
    arrays of the test rows (what the by-run bootstrap intervals resample).
    """
    predict = predict or predict_gp
    rows, seconds, predictions = [], {}, {}
    for name, model in models.items():
        row = {"model": name, "model_kind": getattr(model, "kind", "peer")}
        row["inducing"] = getattr(model, "inducing", None)
        row.update(status=model.status, n_train=model.n_train)
        row["n_test"] = len(y_test)
        if model.ok:
            start = time.perf_counter()
            mean, std = predict(model, X_test, predict_chunk)
            seconds[name] = time.perf_counter() - start
            row.update(regression_metrics(y_test, mean, std))
        else:
            seconds[name] = float("nan")
            mean = std = np.full(len(y_test), np.nan)
            row.update(dict.fromkeys(METRIC_COLUMNS, float("nan")))
        predictions[name] = (mean, std)
        rows.append(row)
    frame = pd.DataFrame(rows, columns=list(RESULT_COLUMNS))
    frame["inducing"] = frame["inducing"].astype("Int64")
    return frame, pd.Series(seconds), predictions


def fit_method_models(
    kernel_expr,
    train: pd.DataFrame,
    validation: pd.DataFrame,
    feature_columns: Sequence[str],
    target: str,
    settings: Mapping,
    random_state=0,
    alpha: float | None = None,
    input_scaling: str = "standard",
) -> tuple[dict[str, FittedGP], pd.DataFrame, dict]:
    """The fitted models of :func:`evaluate_method`, before any test row is read.

    ``settings`` resolved. Returns ``(models, tuning trace, sizes)``: the models
    as :func:`on_all_rows` gives them, and ``sizes`` the ``train_rows``,
    ``train_subsample`` and ``validation_rows`` they used.
    """
    X_all, y_all = design_matrix(train, feature_columns, target, "train")
    rows = subsample_rows(len(y_all), settings["train_subsample"], random_state)
    X_train, y_train = X_all[rows], y_all[rows]
    X_val, y_val = design_matrix(validation, feature_columns, target, "validation")
    val_rows = subsample_rows(len(y_val), settings["validation_subsample"], random_state)
    X_val, y_val = X_val[val_rows], y_val[val_rows]
    exact, trace = fit_models(
        kernel_expr, X_train, y_train, X_val, y_val, settings, random_state, alpha, input_scaling
    )
    models = on_all_rows(exact, X_all, y_all, settings, random_state)
    sizes = {
        "train_rows": int(len(y_all)),
        "train_subsample": int(len(y_train)),
        "validation_rows": int(len(y_val)),
    }
    return models, trace, sizes


def evaluate_method(
    kernel_expr,
    train: pd.DataFrame,
    validation: pd.DataFrame,
    test: pd.DataFrame,
    feature_columns: Sequence[str],
    target: str,
    settings: Mapping | None = None,
    random_state=0,
    alpha: float | None = None,
    return_predictions: bool = False,
    input_scaling: str = "standard",
):
    """Basic, found and final GP models of one method, scored on the test set.

    Parameters
    ----------
    kernel_expr : KernelExpr, its JSON dict, or an sklearn kernel
        the method's chosen kernel (hyperparameters on standardised inputs).
    train, validation, test : DataFrame
        the splits, each with ``feature_columns`` and ``target`` (other
        columns such as ``run_id``/``step`` are ignored).
    feature_columns : sequence of str
    target : str
    settings : mapping, optional
        the ``evaluation`` settings (see ``DEFAULT_EVALUATION_SETTINGS``).
    random_state : int
        seeds the training subsample and the optimizer restarts.
    alpha : float, optional
        the diagonal jitter the search needed (``kernel.json``'s ``alpha``).
    return_predictions : bool
        also return each model's test predictions.
    input_scaling : str
        the search's input transform (``kernel.json``'s ``input_transform``),
        the found model's input scaling (see :func:`fit_models`).

    Returns
    -------
    results : DataFrame
        one row per model (basic, found, final; with more training rows than
        ``sparse.exact_row_limit`` these are sparse GPs on every row and the
        exact subsample fits follow as basic_exact, found_exact, final_exact):
        ``model, model_kind, inducing, status, n_train, n_test, rmse, mae, r2,
        nlpd, coverage95``. Deterministic.
    timings : DataFrame
        ``model, train_seconds, fit_seconds, predict_seconds``; for ``final``,
        ``train_seconds`` is the whole tuning, ``fit_seconds`` the kept fit;
        a sparse model's ``train_seconds`` include its exact start's.
    fitted : dict
        JSON-ready: fitted kernels and log-hyperparameters per model, the
        tuning trace and choice, the subsample size.
    predictions : dict ``model -> (mean, std)``, only with ``return_predictions``
        arrays of the test rows in ``test``'s order.
    """
    settings = resolve_settings(settings)
    models, trace, sizes = fit_method_models(
        kernel_expr,
        train,
        validation,
        feature_columns,
        target,
        settings,
        random_state,
        alpha,
        input_scaling,
    )

    # the test split is read here and nowhere else, after every fit is done
    X_test, y_test = design_matrix(test, feature_columns, target, "test")
    results, predict_seconds, predictions = score_models(
        models, X_test, y_test, settings["predict_chunk"]
    )

    def train_seconds(name):
        model = models[name]
        if model.kind == "sparse":
            return model.info["start_seconds"] + model.fit_seconds
        return model.info["tuning_seconds"] if name.startswith("final") else model.fit_seconds

    timings = pd.DataFrame(
        {
            "model": list(models),
            "train_seconds": [train_seconds(m) for m in models],
            "fit_seconds": [models[m].fit_seconds for m in models],
            "predict_seconds": [predict_seconds[m] for m in models],
        },
        columns=list(TIMING_COLUMNS),
    )
    fitted = {
        "feature_columns": list(feature_columns),
        "target": target,
        **sizes,
        "random_state": random_state,
        "criterion": settings["criterion"],
        "search_input_transform": input_scaling,
        "models": {name: model.summary() for name, model in models.items()},
        "tuning": trace.drop(columns=["chosen"]).to_dict(orient="records"),
        "chosen": models["final"].config.to_dict(),
    }
    if return_predictions:
        return results, timings, json_ready(fitted), predictions
    return results, timings, json_ready(fitted)
