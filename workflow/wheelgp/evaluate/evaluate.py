"""Evaluation of one kernel-search method: basic, found and final models on the test set.

The thesis's three models (section 3.7), fitted by one protocol
(:mod:`wheelgp.evaluate.models`) on the same seeded training subsample:

* ``basic``: ``C * RBF + White`` by maximum marginal likelihood, the kernel a
  user would write without a search;
* ``found``: the method's kernel, fitted the same way, nothing tuned;
* ``final``: the method's kernel with its fit options chosen on the
  validation split (:func:`~wheelgp.evaluate.models.tune_final`). A search
  that records its path (``kernel.json``'s ``path``: the compositional
  search's ARD atoms and its incumbent at each depth) lets the final model
  also choose the kernel on the validation split: the simplest one the
  lowest does not beat (:func:`choose_kernel`).

Every validation score is the deployed model's (:class:`Deployment`): with
more training rows than ``sparse.exact_row_limit``, the sparse GP on every
row that an exact fit becomes.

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

from wheelgp.evaluate.compare import choose_on_validation
from wheelgp.evaluate.metrics import METRIC_COLUMNS, regression_metrics
from wheelgp.evaluate.models import (
    basic_kernel,
    design_matrix,
    evaluation_protocol,
    run_ids,
    tune_final,
    validation_prediction,
    with_validation_variance,
)
from wheelgp.evaluate.settings import beyond_exact_limit, resolve_settings
from wheelgp.gp.fit import (
    FittedGP,
    as_sklearn_kernel,
    fit_gp,
    fit_sparse,
    jitter_from,
    predict_gp,
    subsample_rows,
)
from wheelgp.gp.runs import RowRuns, take_rows
from wheelgp.kernels.expr import KernelExpr

#: The three GP models of every method, in table order.
GP_MODELS = ("basic", "found", "final")
#: Columns of the result table of :func:`evaluate_method` / ``evaluate_peers``
#: (``model_kind``: ``exact``/``sparse`` for a GP, ``peer`` otherwise; ``inducing``: m of a
#: sparse GP; ``noise``: a GP's residual model, ``run`` or ``white``, empty for the other peers;
#: ``white_noise``: a GP's fitted white-noise variance over the target's,
#: :attr:`wheelgp.gp.fit.FittedGP.white_noise`).
RESULT_COLUMNS = (
    "model",
    "model_kind",
    "inducing",
    "noise",
    "white_noise",
    "status",
    "n_train",
    "n_test",
    *METRIC_COLUMNS,
)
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
    path: Sequence = (),
    deploy=None,
    groups_validation=None,
    runs: RowRuns | None = None,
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
    path : sequence of ``(kernel, alpha)``
        the search's other candidates for the final model (``kernel.json``'s
        ``path``, :func:`search_path`), tried by :func:`choose_kernel` when
        ``tuning.search_path`` is on.
    deploy : callable ``FittedGP -> FittedGP``, optional
        what a fit is scored as on the validation rows (:class:`Deployment`).
    groups_validation : array of shape (m,), optional
        the run of each validation row: the unit :func:`choose_kernel`'s
        intervals resample (``None``: every row its own).
    runs : RowRuns, optional
        the run and step of each training row (needed with ``noise: run``).

    Returns
    -------
    models : dict ``{"basic", "found", "final"} -> FittedGP``
    tuning_trace : DataFrame, one row per tuning candidate (column ``kernel``:
        its structure; the path's other kernels first, then the chosen kernel's
        fit options).
    """
    found_kernel = as_sklearn_kernel(kernel, X_train.shape[1])
    basic = fit_gp(
        basic_kernel(X_train.shape[1]),
        X_train,
        y_train,
        evaluation_protocol(settings),
        random_state,
        runs=runs,
    )
    jitter = jitter_from(alpha)
    protocol = evaluation_protocol(settings, input_scaling)
    found = fit_gp(found_kernel, X_train, y_train, protocol, random_state, jitter, runs=runs)
    options = [(found_kernel, jitter, found, structure(kernel))]
    if settings["tuning"]["search_path"]:
        d = X_train.shape[1]
        options += [(as_sklearn_kernel(k, d), jitter_from(a), None, structure(k)) for k, a in path]
    rows = (X_train, y_train, X_validation, y_validation)
    start = time.perf_counter()
    index, fit, kernel_trace = choose_kernel(
        options, *rows, settings, random_state, protocol, deploy, groups_validation, runs
    )
    choose_seconds = time.perf_counter() - start
    chosen_kernel, chosen_jitter = options[index][:2]
    final, trace = tune_final(
        chosen_kernel,
        *rows,
        settings,
        random_state,
        known_fits={protocol: fit},
        jitter=chosen_jitter,
        protocol=protocol,
        deploy=deploy,
        runs=runs,
    )
    final.info["kernel_index"] = index
    # the kernel choice is part of the tuning (the found fit it reused counted once)
    final.info["tuning_seconds"] += choose_seconds + found.fit_seconds - fit.fit_seconds
    trace.insert(0, "kernel", options[index][3])
    for key in ("hyperparameters", "beaten_by_lowest"):  # the kernel's, on its every option
        if key in kernel_trace[index]:
            trace.insert(1, key, kernel_trace[index][key])
    others = [r for i, r in enumerate(kernel_trace) if i != index]
    if others:
        trace = pd.concat([pd.DataFrame(others).assign(chosen=False), trace], ignore_index=True)
    return {"basic": basic, "found": found, "final": final}, trace


def choose_kernel(
    options: Sequence,
    X_train: np.ndarray,
    y_train: np.ndarray,
    X_validation: np.ndarray,
    y_validation: np.ndarray,
    settings: Mapping,
    random_state,
    protocol,
    deploy=None,
    groups_validation=None,
    runs: RowRuns | None = None,
) -> tuple[int, FittedGP, list[dict]]:
    """The final model's kernel among ``options``, chosen on the validation rows.

    ``options`` are ``(kernel, jitter, fit or None, label)``; each is fitted with
    ``protocol`` (a given fit is reused) and scored as deployed. The choice is
    :func:`~wheelgp.evaluate.compare.choose_on_validation`'s on the deployed
    models' validation predictions: the lowest validation ``criterion``, or with
    ``tuning.prefer_simpler`` the kernel with the fewest hyperparameters that the
    lowest does not beat. The first option (the method's found kernel) wins
    ties, so one option is no choice at all. Returns ``(index, its protocol fit,
    one trace row per option)``.
    """
    deploy = deploy or (lambda model: model)
    fits, rows, predictions = [], [], []
    for kernel, jitter, fit, label in options:
        if fit is None:
            fit = fit_gp(kernel, X_train, y_train, protocol, random_state, jitter, runs=runs)
        fits.append(fit)
        model = deploy(fit)
        predictions.append(validation_prediction(model, X_validation, settings))
        rows.append(
            {
                "kernel": label,
                "hyperparameters": int(kernel.n_dims),
                **protocol.to_dict(),
                "status": model.status,
                "scored_kind": model.kind,
            }
        )
    index, scores = choose_on_validation(
        predictions,
        [row["hyperparameters"] for row in rows],
        y_validation,
        groups_validation,
        settings["criterion"],
        settings["tuning"]["prefer_simpler"],
    )
    for row, score in zip(rows, scores, strict=True):
        row.update(score)
    return index, fits[index], rows


def structure(kernel) -> str:
    """A kernel's structure as the trace names it: the expression of a ``KernelExpr`` or
    of its JSON, else the sklearn kernel's own text."""
    if isinstance(kernel, Mapping):
        return str(kernel.get("expression", kernel))
    return str(kernel)


def search_path(kernel_json: Mapping) -> list[tuple[dict, float | None]]:
    """``(kernel, alpha)`` of each entry of a ``kernel.json``'s ``path`` other than the
    kernel itself (none for a method that records no path)."""
    own = kernel_json.get("expression")
    return [(k, k.get("alpha")) for k in kernel_json.get("path", ()) if k["expression"] != own]


class Deployment:
    """The model an exact fit becomes on every training row, memoised.

    With at most ``sparse.exact_row_limit`` training rows (or no limit): the fit
    itself. With more: its sparse refit on every row (:func:`refit_sparse`),
    computed once per fit, so the final model's tuning and :func:`on_all_rows`
    share it.
    """

    def __init__(
        self,
        X_all: np.ndarray,
        y_all: np.ndarray,
        settings: Mapping,
        random_state=0,
        runs: RowRuns | None = None,
    ):
        self.X_all, self.y_all, self.settings, self.runs = X_all, y_all, settings, runs
        self.random_state = random_state
        self.sparse = beyond_exact_limit(len(y_all), settings)
        self._memo: dict[int, tuple[FittedGP, FittedGP]] = {}

    def __call__(self, model: FittedGP) -> FittedGP:
        if not self.sparse:
            return model
        key = id(model.pipeline) if model.pipeline is not None else id(model)
        if key not in self._memo:
            if model.ok:
                sparse = refit_sparse(
                    model, self.X_all, self.y_all, self.settings, self.random_state, self.runs
                )
            else:
                m = min(self.settings["sparse"]["inducing"], len(self.y_all))
                sparse = FittedGP(
                    None,
                    model.config,
                    len(self.y_all),
                    0.0,
                    status=model.status,
                    kind="sparse",
                    inducing=m,
                )
            self._memo[key] = (model, sparse)  # the fit is kept: its id stays unique
        return self._memo[key][1]


def refit_sparse(
    start: FittedGP,
    X_all: np.ndarray,
    y_all: np.ndarray,
    settings: Mapping,
    random_state=0,
    runs: RowRuns | None = None,
) -> FittedGP:
    """``start`` (an exact fit) refitted as a sparse GP on every row of (X_all, y_all).

    Its hyperparameters, bounds and fit options are the start (its run term
    too, with ``runs`` the rows' runs and steps); so is its input scaler,
    because its length scales were fitted on those inputs.
    """
    scaler = copy.deepcopy(start.pipeline[0])
    return fit_sparse(
        start.kernel_,
        X_all,
        y_all,
        start.config,
        settings["sparse"],
        random_state,
        scaler,
        runs=runs,
        run_term=start.run_term_,
    )


def sparse_options(settings: Mapping) -> list[dict]:
    """The sparse deployments a final model and the SE-ARD peer are chosen among.

    Each is ``{"inducing": m, "max_iter": k}``: ``sparse.inducing`` and
    ``sparse.max_iter`` first, then one option varied at a time from them (as
    the tuning varies its options): each other m of ``sparse.inducing_choices``,
    each other k of ``sparse.max_iter_choices``.
    """
    sparse = settings["sparse"]
    first = {"inducing": int(sparse["inducing"]), "max_iter": int(sparse["max_iter"])}
    options = [first]
    for key in ("inducing", "max_iter"):
        for value in sparse.get(f"{key}_choices") or ():
            option = {**first, key: int(value)}
            if option not in options:
                options.append(option)
    return options


def with_sparse(settings: Mapping, option: Mapping) -> dict:
    """``settings`` with the sparse ``option`` (``inducing``, ``max_iter``) set."""
    return {**settings, "sparse": {**settings["sparse"], **option}}


#: The validation score that chooses the sparse deployment (:func:`choose_sparse`).
SPARSE_SCORE = "validation_nlpd"


def choose_sparse(
    start: FittedGP,
    deployed: FittedGP,
    X_all: np.ndarray,
    y_all: np.ndarray,
    X_validation: np.ndarray,
    y_validation: np.ndarray,
    settings: Mapping,
    random_state=0,
    runs: RowRuns | None = None,
    validation_runs=None,
) -> tuple[FittedGP, list[dict]]:
    """``(model, trace)``: the sparse refit of ``start`` on every row with the deployment
    (:func:`sparse_options`: number of inducing inputs, iterations of the bound)
    that the validation runs choose.

    ``deployed`` is its refit with the first option. A larger m moves the
    sparse posterior towards the exact one on every row; iterations of the
    bound move the hyperparameters from the subsample's fit towards what every
    row supports (a white noise that covers the residual across runs instead
    of threading each training run). Whether either helps new runs is the
    validation runs' call, by the rule of the final model's kernel choice
    (:func:`~wheelgp.evaluate.compare.choose_on_validation`): the lowest
    validation NLPD, and with ``tuning.prefer_simpler`` the option with the
    fewest iterations that the lowest does not beat by the by-run 95 %
    interval (``validation_runs``: the run of each validation row), the lower
    NLPD among those. So the numbers of inducing inputs compete on their NLPD
    (a larger m approximates the same model more closely and fits nothing
    more), and iterations, which refit the hyperparameters, are taken only
    where the validation runs, not a few of their rows, show them better. The
    score is the log score of the whole predictive distribution, whatever
    ``criterion`` says: both knobs move the predictive variance as much as
    the mean, so a score of the mean alone can keep an option whose intervals
    are wrong. ``trace`` has one row per option
    (``inducing``, ``max_iter``, ``status``, ``white_noise``, the validation
    scores, ``beaten_by_lowest`` where the rule decided, ``seconds``,
    ``chosen``); it is empty (and ``deployed`` the model) with one option, or
    for a model that is not a fitted sparse GP. An option whose fit fails is
    never chosen.
    """
    options = sparse_options(settings)
    if len(options) == 1 or not deployed.ok or deployed.kind != "sparse":
        return deployed, []
    models = [deployed]
    for option in options[1:]:
        varied = with_sparse(settings, option)
        models.append(refit_sparse(start, X_all, y_all, varied, random_state, runs))
    predictions = [validation_prediction(model, X_validation, settings) for model in models]
    best, scores = choose_on_validation(
        predictions,
        [option["max_iter"] for option in options],  # fewer iterations: the simpler
        y_validation,
        validation_runs,
        SPARSE_SCORE,
        settings["tuning"]["prefer_simpler"],
    )
    trace = [
        {
            **option,
            "status": model.status,
            "white_noise": model.white_noise,
            **score,
            "seconds": model.fit_seconds,
            "chosen": i == best,
        }
        for i, (option, model, score) in enumerate(zip(options, models, scores, strict=True))
    ]
    info = {**deployed.info, **models[best].info}
    # the choice costs every refit: the others' time goes with the start's
    others = sum(model.fit_seconds for i, model in enumerate(models) if i != best)
    info["start_seconds"] = info.get("start_seconds", 0.0) + others
    return replace(models[best], info=info), trace


def on_all_rows(models: Mapping[str, FittedGP], deploy: Deployment) -> dict[str, FittedGP]:
    """The one place that chooses the model kind: exact on the subsample, or sparse on all rows.

    With at most ``sparse.exact_row_limit`` training rows (or no limit) the
    exact models are the result. With more, each of basic, found and final is
    its sparse refit on every training row (``deploy``, started from the exact
    fit, :func:`~wheelgp.gp.fit.fit_sparse`; the tuning's own refits
    are reused), and the exact fits stay as ``basic_exact``, ``found_exact``,
    ``final_exact`` for the comparison. No test set is involved.
    """
    if not deploy.sparse:
        return dict(models)
    sparse: dict[str, FittedGP] = {}
    for name in GP_MODELS:
        fit = deploy(models[name])
        sparse[name] = replace(fit, info=dict(fit.info))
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
        row["noise"] = getattr(model, "noise", None)
        row["white_noise"] = getattr(model, "white_noise", None)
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
    frame["white_noise"] = frame["white_noise"].astype(float)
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

    ``settings`` resolved. Returns ``(models, tuning trace, record)``: the models
    as :func:`on_all_rows` gives them, and ``record`` the ``train_rows``,
    ``train_subsample`` and ``validation_rows`` they used, ``final_kernel``,
    the kernel the final model fitted (``kernel_expr`` or an entry of its
    ``path``; None for a kernel given as an sklearn object), and ``structures``,
    the structure of each of basic, found and final (:func:`structure`).
    """
    X_all, y_all = design_matrix(train, feature_columns, target, "train")
    rows = subsample_rows(len(y_all), settings["train_subsample"], random_state)
    X_train, y_train = X_all[rows], y_all[rows]
    X_val, y_val = design_matrix(validation, feature_columns, target, "validation")
    groups_val = run_ids(validation)
    runs_all = RowRuns.from_frame(train)
    runs = take_rows(runs_all, rows)
    deploy = Deployment(X_all, y_all, settings, random_state, runs_all)
    path = search_path(kernel_expr) if isinstance(kernel_expr, Mapping) else ()
    exact, trace = fit_models(
        kernel_expr,
        X_train,
        y_train,
        X_val,
        y_val,
        settings,
        random_state,
        alpha,
        input_scaling,
        path,
        deploy,
        groups_val,
        runs,
    )
    models = on_all_rows(exact, deploy)
    models["final"], sparse_trace = choose_sparse(
        exact["final"],
        models["final"],
        X_all,
        y_all,
        X_val,
        y_val,
        settings,
        random_state,
        runs_all,
        groups_val,
    )
    models["final"] = with_validation_variance(models["final"], X_val, y_val, settings)
    if isinstance(kernel_expr, Mapping):
        kernels = [kernel_expr, *(k for k, _ in path)]
        chosen = kernels[exact["final"].info["kernel_index"]]
        final_kernel = {k: v for k, v in chosen.items() if k != "path"}
    else:
        final_kernel = kernel_expr.to_json() if hasattr(kernel_expr, "to_json") else None
    basic = KernelExpr.from_sklearn(basic_kernel(X_all.shape[1]))
    record = {
        "train_rows": int(len(y_all)),
        "train_subsample": int(len(y_train)),
        "validation_rows": int(len(y_val)),
        "final_kernel": final_kernel,
        "sparse_choice": sparse_trace,
        "structures": {
            "basic": str(basic),
            "found": structure(kernel_expr),
            "final": structure(final_kernel if final_kernel is not None else kernel_expr),
        },
    }
    return models, trace, record


def _timing_table(models, predict_seconds) -> pd.DataFrame:
    """``model, train_seconds, fit_seconds, predict_seconds`` of every model: for
    ``final`` the whole tuning; a sparse model's include its exact start's."""

    def train_seconds(name):
        model = models[name]
        if model.kind == "sparse":
            return model.info["start_seconds"] + model.fit_seconds
        return model.info["tuning_seconds"] if name.startswith("final") else model.fit_seconds

    return pd.DataFrame(
        {
            "model": list(models),
            "train_seconds": [train_seconds(m) for m in models],
            "fit_seconds": [models[m].fit_seconds for m in models],
            "predict_seconds": [predict_seconds[m] for m in models],
        },
        columns=list(TIMING_COLUMNS),
    )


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
    return_models: bool = False,
):
    """Basic, found and final GP models of one method, scored on the test set.

    Parameters
    ----------
    kernel_expr : KernelExpr, its JSON dict, or an sklearn kernel
        the method's chosen kernel (hyperparameters on standardised inputs);
        a ``kernel.json`` dict with a ``path`` also offers the final model the
        search's other kernels, its ARD atoms and earlier incumbents
        (:func:`fit_models`).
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
        tuning trace and choice, the subsample size, and ``final_kernel``: the
        structure the final model fitted (the method's kernel, or the entry of
        its ``path`` the validation rows chose), with its starting values.
    predictions : dict ``model -> (mean, std)``, only with ``return_predictions``
        arrays of the test rows in ``test``'s order.
    models : dict ``model -> FittedGP``, only with ``return_models`` (last)
        the fitted models themselves (the surrogate stage exports the final one).
    """
    settings = resolve_settings(settings)
    models, trace, record = fit_method_models(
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

    timings = _timing_table(models, predict_seconds)
    fitted = {
        "feature_columns": list(feature_columns),
        "target": target,
        **record,
        "random_state": random_state,
        "criterion": settings["criterion"],
        "search_input_transform": input_scaling,
        "models": {name: model.summary() for name, model in models.items()},
        "tuning": trace.to_dict(orient="records"),
        "chosen": models["final"].config.to_dict(),
    }
    out = (results, timings, json_ready(fitted))
    if return_predictions:
        out += (predictions,)
    return (*out, models) if return_models else out
