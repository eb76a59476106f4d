"""The GP fitting protocol shared by the basic, found and final models.

One protocol fits every GP of the evaluation stage:

1. a seeded subsample of the training split (``train_subsample`` rows,
   because exact GP regression costs O(n^3));
2. inputs scaled by a transformer fitted on those rows (standard scaling by
   default: the search stage standardised with the training mean/std, so a
   found kernel's length scales mean the same thing here);
3. ``FastGaussianProcessRegressor(normalize_y=True)`` fitted by maximum
   marginal likelihood (ML-II), starting from the kernel's hyperparameters,
   with the diagonal jitter the search needed as the first rung of the
   jitter ladder (:func:`wheelgp.gp.fit.fit_gp`, the project's one fitting
   module; its names are re-exported here);
4. predictions, with the predictive standard deviation of the *observed*
   target (the ``WhiteKernel`` noise included), in chunks.

The final model's tuning (:func:`tune_final`) varies the fitting options of
step 2-3 and chooses on the validation split. Nothing in this module takes
a test set: only :func:`wheelgp.evaluate.evaluate.evaluate_method` reads it,
after every model is fitted.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np
import pandas as pd
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Kernel, WhiteKernel

from wheelgp.contract import RUN_ID
from wheelgp.evaluate.compare import lowest
from wheelgp.evaluate.metrics import nlpd, rmse

# the fitting itself lives in wheelgp.gp.fit; re-exported here for the evaluation stage
from wheelgp.gp.fit import (
    DEFAULT_JITTER,
    PROTOCOL,
    FitConfig,
    FittedGP,
    as_sklearn_kernel,
    fit_gp,
    has_white_noise,
    predict_gp,
)

__all__ = [
    "evaluation_protocol",
    "basic_kernel",
    "design_matrix",
    "tune_final",
    "tuning_candidates",
    "validation_prediction",
    "validation_scores",
]


def basic_kernel(n_features: int | None = None, ard: bool = False) -> Kernel:
    """The kernel a user would write without a search: ``C * RBF + White``.

    .. math:: k(x, x') = \\sigma_f^2 \\exp(-\\lVert x - x'\\rVert^2 / 2\\ell^2)
              + \\sigma_n^2 \\delta_{x x'}

    with sklearn's default starting values and bounds. ``ard=True`` gives one
    length scale per input dimension (needs ``n_features``).
    """
    if ard:
        if not n_features:
            raise ValueError("basic_kernel: ard=True needs n_features")
        length_scale = np.ones(n_features)
    else:
        length_scale = 1.0
    return ConstantKernel() * RBF(length_scale=length_scale) + WhiteKernel()


def run_ids(frame: pd.DataFrame) -> np.ndarray | None:
    """The run of each row of a split's table (its ``run_id``), None where it has none:
    the groups of every by-run interval and choice."""
    return frame[RUN_ID].to_numpy() if RUN_ID in frame else None


def design_matrix(
    frame: pd.DataFrame, feature_columns: Sequence[str], target: str, split: str
) -> tuple[np.ndarray, np.ndarray]:
    """``(X, y)`` as float arrays from a split's table, with errors that name the column."""
    missing = [c for c in [*feature_columns, target] if c not in frame.columns]
    if missing:
        raise ValueError(f"evaluate: the {split} split has no column(s) {missing}")
    if len(frame) == 0:
        raise ValueError(f"evaluate: the {split} split is empty")
    out = []
    for columns in (list(feature_columns), [target]):
        block = frame[columns]
        for column in columns:
            if not pd.api.types.is_numeric_dtype(block[column]):
                raise ValueError(f"evaluate: {split} column {column!r} is not numeric")
        values = block.to_numpy(dtype=float)
        if not np.all(np.isfinite(values)):
            bad = int(np.argwhere(~np.isfinite(values))[0, 0])
            column = columns[int(np.argwhere(~np.isfinite(values[bad]))[0, 0])]
            raise ValueError(f"evaluate: {split} row {bad} column {column!r} is NaN or infinite")
        out.append(values)
    return out[0], out[1][:, 0]


def evaluation_protocol(settings: Mapping, input_scaling: str = "standard") -> FitConfig:
    """:data:`PROTOCOL` with the evaluation's ``input_scaling``.

    The fit options every evaluation GP starts from (basic, found, the SE-ARD
    peer, the first tuning candidate), so one setting reaches all of them alike.
    """
    return replace(PROTOCOL, input_scaling=input_scaling, noise=settings["noise"])


def tuning_candidates(tuning: Mapping, protocol: FitConfig = PROTOCOL) -> list[FitConfig]:
    """The final model's candidate fit options, protocol first, duplicates removed.

    The protocol plus, for each option in turn, every listed value different
    from the protocol's with the other options at the protocol's values
    (one option at a time). ``protocol`` is the found model's (the standard
    :data:`PROTOCOL`, or its input scaling replaced by the search's input
    transform).
    """
    axes = ("n_restarts", "noise_floor", "input_scaling", "normalize_y")
    candidates = [protocol]
    for axis in axes:
        for value in tuning[axis]:
            candidates.append(replace(protocol, **{axis: value}))
    unique: list[FitConfig] = []
    for c in candidates:
        if c not in unique:
            unique.append(c)
    return unique


def validation_scores(
    model: FittedGP, X_validation, y_validation, settings: Mapping, prediction=None
) -> dict:
    """``status``, ``scored_kind``, ``validation_rmse`` and ``validation_nlpd`` of a fit
    (NaN scores for a failed one). ``prediction``: its ``(mean, std)`` of the
    validation rows, if already computed (:func:`validation_prediction`)."""
    row = {"status": model.status, "scored_kind": model.kind}
    if prediction is None:
        prediction = validation_prediction(model, X_validation, settings)
    if prediction is not None:
        mean, std = prediction
        row["validation_rmse"] = rmse(y_validation, mean)
        row["validation_nlpd"] = nlpd(y_validation, mean, std)
    else:
        row["validation_rmse"] = row["validation_nlpd"] = float("nan")
    return row


def validation_prediction(model: FittedGP, X_validation, settings: Mapping):
    """A fit's ``(mean, std)`` of the validation rows; None for a failed fit."""
    return predict_gp(model, X_validation, settings["predict_chunk"]) if model.ok else None


def fit_validation_variance(y, mean, std) -> float:
    """The variance v >= 0 that, added to every predictive variance, maximises the log
    likelihood of held-out rows ``y`` under ``(mean, std)``.

    Rows of one run share what the inputs do not explain; a GP fitted to the
    training runs' rows learns their residual within those runs, and a new
    run's rows then miss by more than its predictive variance says. ``v`` is
    that extra variance, estimated on runs the fit never saw: 0 where the
    predictive variances already cover the residuals. One-dimensional, on
    ``log v`` (bounded by ten times the mean squared residual), and kept only
    where it scores better than ``v = 0``.
    """
    from scipy.optimize import minimize_scalar

    y, mean, std = (np.asarray(a, dtype=float) for a in (y, mean, std))
    r2, s2 = (y - mean) ** 2, std**2

    def loss(v):
        total = s2 + v
        return float(np.mean(np.log(total) + r2 / total))

    if not np.all(np.isfinite(r2)) or not r2.mean() > 0:
        return 0.0
    top = float(np.log(10.0 * r2.mean()))
    found = minimize_scalar(lambda t: loss(np.exp(t)), bounds=(top - 40.0, top), method="bounded")
    v = float(np.exp(found.x))
    return v if loss(v) < loss(0.0) else 0.0


def with_validation_variance(
    model: FittedGP, X_validation, y_validation, settings: Mapping
) -> FittedGP:
    """``model`` with its :func:`fit_validation_variance` on the validation rows added to
    every predictive variance (``FittedGP.validation_variance``; the mean is
    unchanged), where ``settings["validation_variance"]`` asks for it; a failed fit
    as it is."""
    if not settings["validation_variance"] or not model.ok:
        return model
    own = replace(model, validation_variance=0.0)
    mean, std = predict_gp(own, X_validation, settings["predict_chunk"])
    return replace(model, validation_variance=fit_validation_variance(y_validation, mean, std))


def same_units(a: FitConfig, b: FitConfig) -> bool:
    """Two fit options whose hyperparameters mean the same: same input scaling and
    target normalisation."""
    return a.input_scaling == b.input_scaling and a.normalize_y == b.normalize_y


def tune_final(
    kernel,
    X_train: np.ndarray,
    y_train: np.ndarray,
    X_validation: np.ndarray,
    y_validation: np.ndarray,
    settings: Mapping,
    random_state=0,
    known_fits: Mapping[FitConfig, FittedGP] | None = None,
    jitter: Sequence[float] = DEFAULT_JITTER,
    protocol: FitConfig = PROTOCOL,
    deploy=None,
    runs=None,
) -> tuple[FittedGP, pd.DataFrame]:
    """Choose the final model's fit options on the validation split.

    Every candidate of :func:`tuning_candidates` is fitted on the training
    rows given and scored on the validation rows by RMSE and NLPD; the one
    with the lowest ``settings["criterion"]`` is kept (ties: the earlier
    candidate, so the untuned protocol wins unless something is better).
    A candidate in the protocol's units (same input scaling and target
    normalisation) starts from the protocol fit's optimum when ``known_fits``
    holds it, the others from ``kernel``'s values. The score is the *deployed*
    model's, ``deploy(fit)``: with more training rows than the exact-row
    limit, the sparse GP on every row that the fit becomes
    (:class:`wheelgp.evaluate.evaluate.Deployment`); a short length scale that
    helps 600 rows can hurt that model. ``deploy`` None: the fit itself.
    This function has no test-set argument by design.

    Parameters
    ----------
    kernel : sklearn kernel or KernelExpr
    X_train, y_train : arrays of shape (n, d), (n,)
        the (subsampled) training rows.
    X_validation, y_validation : arrays of shape (m, d), (m,)
    settings : resolved evaluation settings (see ``resolve_settings``).
    random_state : int
    known_fits : mapping FitConfig -> FittedGP, optional
        fits already made on the same rows (the found model), reused as is.
    jitter : sequence of float
        the alpha ladder of every fit (see :func:`wheelgp.gp.fit.jitter_from`).
    protocol : FitConfig
        the first candidate, from which ``one_at_a_time`` varies one option.
    deploy : callable ``FittedGP -> FittedGP``, optional
        the model a fit is scored as (see above).
    runs : RowRuns, optional
        the training rows' runs and steps (needed with the protocol's ``noise: run``).

    Returns
    -------
    best : FittedGP
        the chosen model (a copy; the exact fit, not its deployed form);
        ``info["tuning_seconds"]`` is the time of the whole tuning, reused
        fits' own fit time included.
    trace : DataFrame
        one row per candidate: options, status, scored_kind (``exact`` or
        ``sparse``: the deployed model scored), validation_rmse,
        validation_nlpd, chosen.
    """
    start = time.perf_counter()
    deploy = deploy or (lambda model: model)
    kernel = as_sklearn_kernel(kernel, X_train.shape[1])
    known_fits = dict(known_fits or {})
    white = has_white_noise(kernel)
    # options in the protocol's units start from its optimum (a warm start: fewer
    # iterations, and restarts that can only improve on it)
    warm = known_fits.get(protocol)
    warm = warm if warm is not None and warm.ok else None
    rows, models = [], []
    reused_seconds = 0.0
    for config in tuning_candidates(settings["tuning"], protocol):
        if config.noise_floor is not None and not white:
            continue  # a noise floor without a noise term is the protocol again
        model = known_fits.get(config)
        if model is None:
            start_from = (
                warm.kernel_ if warm is not None and same_units(config, protocol) else kernel
            )
            model = fit_gp(start_from, X_train, y_train, config, random_state, jitter, runs=runs)
        else:
            reused_seconds += model.fit_seconds
        rows.append(
            {
                **config.to_dict(),
                **validation_scores(deploy(model), X_validation, y_validation, settings),
            }
        )
        models.append(model)
    trace = pd.DataFrame(rows)
    best_index = lowest(trace[settings["criterion"]])
    trace["chosen"] = np.arange(len(trace)) == best_index
    # the final model's cost is the whole tuning, including a reused fit's own time
    tuning_seconds = time.perf_counter() - start + reused_seconds
    best = replace(models[best_index], info={**models[best_index].info})
    best.info["tuning_seconds"] = tuning_seconds
    return best, trace
