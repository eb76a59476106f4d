"""The GP fitting protocol shared by the basic, found and final models.

One protocol fits every GP of the evaluation stage:

1. a seeded subsample of the training split (``train_subsample`` rows,
   because exact GP regression costs O(n^3));
2. inputs scaled by a transformer fitted on those rows (standard scaling by
   default: the search stage standardised with the training mean/std, so a
   found kernel's length scales mean the same thing here);
3. ``FastGaussianProcessRegressor(normalize_y=True)`` fitted by maximum
   marginal likelihood (ML-II), starting from the kernel's hyperparameters;
4. predictions, with the predictive standard deviation of the *observed*
   target (the ``WhiteKernel`` noise included), in chunks.

The final model's tuning (:func:`tune_final`) varies the fitting options of
step 2-3 and chooses on the validation split. Nothing in this module takes
a test set: only :func:`wheelgp.evaluate.evaluate.evaluate_method` reads it,
after every model is fitted.
"""

from __future__ import annotations

import copy
import itertools
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace

import numpy as np
import pandas as pd
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Kernel, WhiteKernel
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import FunctionTransformer, RobustScaler, StandardScaler

from wheelgp.evaluate.metrics import nlpd, rmse
from wheelgp.gp import FastGaussianProcessRegressor


@dataclass(frozen=True)
class FitConfig:
    """Options of one GP fit (the axes of the final model's tuning).

    Attributes
    ----------
    n_restarts : int
        optimizer restarts from log-uniform draws inside the bounds.
    noise_floor : float or None
        lower bound of every ``WhiteKernel`` noise level (standardised target
        variance units when ``normalize_y``); ``None`` keeps the kernel's own.
    input_scaling : {"standard", "robust", "none"}
    normalize_y : bool
    """

    n_restarts: int = 0
    noise_floor: float | None = None
    input_scaling: str = "standard"
    normalize_y: bool = True

    def to_dict(self) -> dict:
        return asdict(self)

    def label(self) -> str:
        floor = "own" if self.noise_floor is None else f"{self.noise_floor:g}"
        return (
            f"restarts={self.n_restarts}, noise_floor={floor}, "
            f"scaling={self.input_scaling}, normalize_y={self.normalize_y}"
        )


#: The protocol of the basic and found models (and the tuning's first candidate).
PROTOCOL = FitConfig()


@dataclass
class FittedGP:
    """A GP pipeline fitted by :func:`fit_gp`, or the record of a failed fit."""

    pipeline: Pipeline | None
    config: FitConfig
    n_train: int
    fit_seconds: float
    convergence_warnings: int = 0
    status: str = "ok"
    info: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def kernel_(self) -> Kernel | None:
        return None if self.pipeline is None else self.pipeline[-1].kernel_

    def summary(self) -> dict:
        """JSON-ready description: fitted kernel, log-hyperparameters, LML, options."""
        out = {
            "status": self.status,
            "config": self.config.to_dict(),
            "n_train": self.n_train,
            "convergence_warnings": self.convergence_warnings,
        }
        if self.ok:
            gp = self.pipeline[-1]
            out["kernel"] = str(gp.kernel_)
            out["theta"] = [float(v) for v in gp.kernel_.theta]
            out["n_hyperparameters"] = int(gp.kernel_.n_dims)
            out["log_marginal_likelihood"] = float(gp.log_marginal_likelihood_value_)
        return out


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


def as_sklearn_kernel(kernel, n_features: int | None = None) -> Kernel:
    """A fresh sklearn kernel from a ``KernelExpr``, its JSON dict, or a kernel.

    ``n_features`` resolves an unfitted ``(ard)`` kernel's length-scale vector.
    """
    if isinstance(kernel, Kernel):
        return copy.deepcopy(kernel)
    if hasattr(kernel, "to_sklearn"):
        return kernel.to_sklearn(n_features)
    if isinstance(kernel, Mapping):
        from wheelgp.kernels import KernelExpr

        return KernelExpr.from_json(kernel).to_sklearn(n_features)
    raise TypeError(f"cannot make an sklearn kernel from {type(kernel).__name__}")


def _kernel_parts(kernel: Kernel) -> list[Kernel]:
    parts = [kernel]
    parts.extend(v for v in kernel.get_params(deep=True).values() if isinstance(v, Kernel))
    return parts


def has_white_noise(kernel: Kernel) -> bool:
    """Whether any part of ``kernel`` is a ``WhiteKernel``."""
    return any(isinstance(part, WhiteKernel) for part in _kernel_parts(kernel))


def with_noise_floor(kernel: Kernel, floor: float | None) -> Kernel:
    """A copy of ``kernel`` whose ``WhiteKernel`` noise levels are bounded below by ``floor``.

    The starting noise level is raised to the floor when below it; a fixed
    noise level is left alone. ``floor=None`` returns an unchanged copy.
    """
    kernel = copy.deepcopy(kernel)
    if floor is None:
        return kernel
    for part in _kernel_parts(kernel):
        if not isinstance(part, WhiteKernel) or part.noise_level_bounds == "fixed":
            continue
        low, high = np.asarray(part.noise_level_bounds, dtype=float)
        if floor >= high:
            raise ValueError(
                f"noise_floor {floor:g} is not below the WhiteKernel upper bound {high:g}"
            )
        part.noise_level_bounds = (max(float(low), float(floor)), float(high))
        part.noise_level = float(np.clip(part.noise_level, part.noise_level_bounds[0], high))
    return kernel


def make_scaler(input_scaling: str):
    """The input transformer of a fit: standard, robust (median/IQR) or identity."""
    if input_scaling == "standard":
        return StandardScaler()
    if input_scaling == "robust":
        return RobustScaler()
    if input_scaling == "none":
        return FunctionTransformer(None)
    raise ValueError(f"unknown input_scaling {input_scaling!r} (standard, robust, none)")


def subsample_rows(n_rows: int, size: int | None, random_state) -> np.ndarray:
    """Sorted indices of ``size`` of ``n_rows`` rows drawn with ``random_state`` (all if fewer)."""
    if size is None or size >= n_rows:
        return np.arange(n_rows)
    rng = np.random.default_rng(random_state)
    return np.sort(rng.choice(n_rows, size=size, replace=False))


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


def fit_gp(kernel, X: np.ndarray, y: np.ndarray, config: FitConfig = PROTOCOL, random_state=0):
    """Fit one GP by ML-II under ``config``; a numerical failure is returned, not raised.

    Parameters
    ----------
    kernel : sklearn kernel or KernelExpr
        starting structure and hyperparameters (its bounds are the search box).
    X : ndarray of shape (n, d)
    y : ndarray of shape (n,)
    config : FitConfig
    random_state : int
        seeds the optimizer restarts.

    Returns
    -------
    FittedGP
    """
    kernel = with_noise_floor(as_sklearn_kernel(kernel, X.shape[1]), config.noise_floor)
    gp = FastGaussianProcessRegressor(
        kernel=kernel,
        normalize_y=config.normalize_y,
        n_restarts_optimizer=config.n_restarts,
        random_state=random_state,
    )
    pipeline = Pipeline([("scale", make_scaler(config.input_scaling)), ("gp", gp)])
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ConvergenceWarning)
        try:
            pipeline.fit(X, y)
            status = "ok"
        except (np.linalg.LinAlgError, ValueError, FloatingPointError) as error:
            # a singular covariance at some hyperparameters is a property of the
            # candidate, not a bug: record it so tuning and tables can say so
            pipeline, status = None, f"failed: {type(error).__name__}: {error}"
    seconds = time.perf_counter() - start
    n_warnings = sum(issubclass(w.category, ConvergenceWarning) for w in caught)
    return FittedGP(pipeline, config, len(y), seconds, n_warnings, status)


def predict_gp(model: FittedGP, X: np.ndarray, chunk: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """Predictive mean and std (observation noise included), ``chunk`` rows at a time."""
    if not model.ok:
        raise ValueError(f"cannot predict with a failed fit ({model.status})")
    means, stds = [], []
    for start in range(0, X.shape[0], chunk):
        mean, std = model.pipeline.predict(X[start : start + chunk], return_std=True)
        means.append(mean)
        stds.append(std)
    mean, std = np.concatenate(means), np.concatenate(stds)
    # sklearn clips the predictive variance at 0; a zero std has no density
    return mean, np.maximum(std, 1e-12)


def tuning_candidates(tuning: Mapping) -> list[FitConfig]:
    """The final model's candidate fit options, protocol first, duplicates removed.

    ``tuning["search"] == "one_at_a_time"``: the protocol plus, for each option
    in turn, every listed value different from the protocol's with the other
    options at the protocol's values. ``"grid"``: the protocol plus the product
    of all lists.
    """
    axes = ("n_restarts", "noise_floor", "input_scaling", "normalize_y")
    candidates = [PROTOCOL]
    if tuning["search"] == "grid":
        for values in itertools.product(*(tuning[a] for a in axes)):
            candidates.append(FitConfig(**dict(zip(axes, values, strict=True))))
    else:
        for axis in axes:
            for value in tuning[axis]:
                candidates.append(replace(PROTOCOL, **{axis: value}))
    unique: list[FitConfig] = []
    for c in candidates:
        if c not in unique:
            unique.append(c)
    return unique


def tune_final(
    kernel,
    X_train: np.ndarray,
    y_train: np.ndarray,
    X_validation: np.ndarray,
    y_validation: np.ndarray,
    settings: Mapping,
    random_state=0,
    known_fits: Mapping[FitConfig, FittedGP] | None = None,
) -> tuple[FittedGP, pd.DataFrame]:
    """Choose the final model's fit options on the validation split.

    Every candidate of :func:`tuning_candidates` is fitted on the training
    rows given and scored on the validation rows by RMSE and NLPD; the one
    with the lowest ``settings["criterion"]`` is kept (ties: the earlier
    candidate, so the untuned protocol wins unless something is better).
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

    Returns
    -------
    best : FittedGP
        the chosen model (a copy); ``info["tuning_seconds"]`` is the time of
        the whole tuning, reused fits' own fit time included.
    trace : DataFrame
        one row per candidate: options, status, validation_rmse, validation_nlpd,
        chosen.
    """
    start = time.perf_counter()
    kernel = as_sklearn_kernel(kernel, X_train.shape[1])
    known_fits = dict(known_fits or {})
    white = has_white_noise(kernel)
    rows, models = [], []
    reused_seconds = 0.0
    for config in tuning_candidates(settings["tuning"]):
        if config.noise_floor is not None and not white:
            continue  # a noise floor without a noise term is the protocol again
        model = known_fits.get(config)
        if model is None:
            model = fit_gp(kernel, X_train, y_train, config, random_state)
        else:
            reused_seconds += model.fit_seconds
        row = {**config.to_dict(), "status": model.status}
        if model.ok:
            mean, std = predict_gp(model, X_validation, settings["predict_chunk"])
            row["validation_rmse"] = rmse(y_validation, mean)
            row["validation_nlpd"] = nlpd(y_validation, mean, std)
        else:
            row["validation_rmse"] = row["validation_nlpd"] = float("nan")
        rows.append(row)
        models.append(model)
    trace = pd.DataFrame(rows)
    scores = trace[settings["criterion"]].to_numpy(dtype=float)
    if np.all(np.isnan(scores)):
        best_index = 0
    else:
        best_index = int(np.nanargmin(scores))
    trace["chosen"] = np.arange(len(trace)) == best_index
    # the final model's cost is the whole tuning, including a reused fit's own time
    tuning_seconds = time.perf_counter() - start + reused_seconds
    best = replace(models[best_index], info={**models[best_index].info})
    best.info["tuning_seconds"] = tuning_seconds
    return best, trace
