"""Fit a GP with this kernel on these rows: the one place that does it.

Every GP of the project (search candidates, the evaluation's basic, found
and final models, the learning curves, :class:`~wheelgp.search.KernelSearchRegressor`)
is fitted through this module:

* :func:`subsample_rows`: the seeded training subsample (exact GP regression
  costs O(n^3), so every stage fits on a subsample of the training split);
* :func:`fit_with_jitter`: the failure-tolerant fit. The diagonal jitter
  ``alpha`` is tried rung by rung (:data:`DEFAULT_JITTER`, a larger jitter
  rescues a numerically singular K, e.g. a periodic kernel on several
  inputs); a numerical failure at every rung is returned, never raised. The
  ``alpha`` a fit needed is recorded, carried from the search into
  ``kernel.json``/``info.json`` and is the first rung downstream
  (:func:`jitter_from`);
* :class:`RestartingLBFGS`: the search's optimiser (inherited hyperparameters
  reused, new ones restarted);
* :func:`fit_gp` / :func:`predict_gp`: the evaluation protocol's fit
  (scaler + GP pipeline, sklearn's L-BFGS-B with ``n_restarts`` random
  restarts) and its chunked prediction.
"""

from __future__ import annotations

import copy
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field

import numpy as np
import scipy.optimize
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process.kernels import RBF, Kernel, RationalQuadratic, WhiteKernel
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import (
    FunctionTransformer,
    QuantileTransformer,
    RobustScaler,
    StandardScaler,
)

from wheelgp.gp.likelihood import FastGaussianProcessRegressor
from wheelgp.gp.runs import NOISE_MODELS, RowRuns, RunTerm

#: The jitter ladder: ``alpha`` values added to K's diagonal, tried in turn.
DEFAULT_JITTER: tuple[float, ...] = (1e-10, 1e-6, 1e-3)

#: Errors that mean "this kernel cannot be fitted on these rows", not a bug.
NUMERICAL_ERRORS = (np.linalg.LinAlgError, ValueError, FloatingPointError)


def subsample_rows(
    n_rows: int, size: int | None, random_state, *, nested: bool = False
) -> np.ndarray:
    """Indices of ``size`` of ``n_rows`` rows drawn with ``random_state`` (all if fewer).

    The default draw, ``default_rng(random_state).choice(n_rows, size)`` sorted,
    is the one every stage uses: the search's subsample, the evaluation's
    training and validation rows and the estimator's refit rows, so the same
    seed and size give the same rows everywhere. ``nested=True`` returns the
    first ``size`` entries of one seeded permutation instead (unsorted): the
    subsets of one seed are nested, as the learning curves need.
    """
    if nested:
        order = np.random.default_rng(random_state).permutation(n_rows)
        return order if size is None else order[:size]
    if size is None or size >= n_rows:
        return np.arange(n_rows)
    rng = np.random.default_rng(random_state)
    return np.sort(rng.choice(n_rows, size=int(size), replace=False))


def jitter_from(alpha: float | None, ladder: Sequence[float] = DEFAULT_JITTER) -> list[float]:
    """The ladder starting at the ``alpha`` a fit already needed (``None``: the whole ladder)."""
    if alpha is None or not np.isfinite(alpha):
        return list(ladder)
    return [float(alpha), *(float(a) for a in ladder if a > alpha)]


def fit_with_jitter(
    make: Callable[[float], object], X, y, jitter: Sequence[float], check=None, fit_params=None
) -> tuple[object | None, float, str]:
    """Fit ``make(alpha)`` on (X, y) for each ``alpha`` in ``jitter`` until one works.

    ``fit_params`` go to every ``fit`` (e.g. the rows' runs for the run term).

    ``check(model)`` may raise one of :data:`NUMERICAL_ERRORS` to reject a fit
    (e.g. a non-finite prediction). Returns ``(model, alpha, message)``: the
    first model that fitted and its alpha, with the last failure's message (or
    ``""``); ``(None, nan, message)`` when every rung failed.
    """
    message = ""
    for alpha in jitter:
        model = make(float(alpha))
        try:
            with np.errstate(all="ignore"):
                model.fit(X, y, **(fit_params or {}))
                if check is not None:
                    check(model)
        except NUMERICAL_ERRORS as err:
            message = f"alpha={alpha:g}: {type(err).__name__}: {str(err)[:200]}"
            continue
        return model, float(alpha), message
    return None, float("nan"), message


def random_starts(theta, mask, bounds, n: int, seed: int) -> list[np.ndarray]:
    """``n`` draws ``theta + N(0, 1)`` (log space) on the ``mask`` entries, clipped to bounds.

    The one random-restart draw of every GP fit: :class:`RestartingLBFGS`'s restarts
    and the search's polish and depth-1 starts (:mod:`wheelgp.search.starts`).
    """
    rng = np.random.default_rng(seed)
    theta = np.asarray(theta, dtype=float)
    out = []
    for _ in range(int(n)):
        step = np.where(mask, rng.normal(size=len(theta)), 0.0)
        out.append(np.clip(theta + step, bounds[:, 0], bounds[:, 1]))
    return out


class RestartingLBFGS:
    """Optimiser for sklearn's GPR: L-BFGS-B from the initial θ, then further starts.

    Following Duvenaud et al. (2013), hyperparameters a candidate inherits from its
    parent are reused; new ones start at ``θ0 + N(0, 1)`` in log space (clipped to
    the bounds), i.e. within about a factor e of the defaults, in ``restarts``
    further starts. With no new hyperparameters every entry is perturbed. A new
    periodic kernel also gets one start at its periodogram period
    (``period_starts``: theta index -> log period).
    """

    def __init__(
        self, restarts=0, seed=0, mask=None, max_iter=200, period_starts=None, extra_starts=()
    ):
        self.restarts, self.seed, self.mask, self.max_iter = restarts, seed, mask, max_iter
        self.period_starts = period_starts or {}
        self.extra_starts = list(extra_starts)

    def __call__(self, obj_func, initial_theta, bounds):
        initial_theta = np.asarray(initial_theta, float)
        if self.mask is not None and self.mask.any():
            mask = self.mask
        else:
            mask = np.ones(len(initial_theta), dtype=bool)
        # θ may carry trailing run-term hyperparameters (gp.runs) the mask and
        # the extra starts do not know: those keep their start and are not perturbed
        if len(mask) < len(initial_theta):
            mask = np.concatenate([mask, np.zeros(len(initial_theta) - len(mask), bool)])
        starts = [initial_theta]
        if self.period_starts:
            start = starts[0].copy()
            for index, log_period in self.period_starts.items():
                start[index] = np.clip(log_period, bounds[index, 0], bounds[index, 1])
            starts.append(start)
        for t in self.extra_starts:
            t = np.asarray(t, float)
            t = np.concatenate([t, initial_theta[len(t) :]])
            starts.append(np.clip(t, bounds[:, 0], bounds[:, 1]))
        starts.extend(random_starts(initial_theta, mask, bounds, self.restarts, self.seed))
        best = None
        for theta0 in starts:
            f0 = obj_func(theta0)[0]
            if not np.isfinite(f0):
                continue
            res = scipy.optimize.minimize(
                obj_func,
                theta0,
                method="L-BFGS-B",
                jac=True,
                bounds=bounds,
                options={"maxiter": int(self.max_iter)},
            )
            if np.isfinite(res.fun) and (best is None or res.fun < best.fun):
                best = res
        if best is None:
            raise np.linalg.LinAlgError("no optimiser start gave a positive definite K")
        return best.x, best.fun


# --------------------------------------------------------------------------- evaluation protocol
@dataclass(frozen=True)
class FitConfig:
    """Options of one evaluation GP fit (the axes of the final model's tuning).

    Attributes
    ----------
    n_restarts : int
        optimizer restarts from log-uniform draws inside the bounds.
    noise_floor : float or None
        lower bound of every ``WhiteKernel`` noise level (standardised target
        variance units when ``normalize_y``); ``None`` keeps the kernel's own.
    length_scale_floor : float or None
        lower bound of every RBF, Matern and rational-quadratic length scale,
        in units of the scaled inputs (:func:`with_length_scale_floor`);
        ``None`` keeps the kernel's own.
    input_scaling : {"standard", "robust", "rank_gauss", "none"}
        ``rank_gauss``: each input mapped through its empirical CDF on the
        training rows to a standard normal (for heavy-tailed or sharply
        nonlinear inputs such as slip near standstill).
    normalize_y : bool
    noise : {"white", "run"}
        the residual model (:mod:`wheelgp.gp.runs`): white noise only (the
        thesis's models), or white noise plus the run term fitted with the
        kernel (the fit then needs the rows' runs and steps).
    """

    n_restarts: int = 0
    noise_floor: float | None = None
    input_scaling: str = "standard"
    normalize_y: bool = True
    length_scale_floor: float | None = None
    noise: str = "white"

    def to_dict(self) -> dict:
        return asdict(self)

    def label(self) -> str:
        floor = "own" if self.noise_floor is None else f"{self.noise_floor:g}"
        label = (
            f"restarts={self.n_restarts}, noise_floor={floor}, "
            f"scaling={self.input_scaling}, normalize_y={self.normalize_y}"
        )
        if self.length_scale_floor is not None:
            label += f", length_scale_floor={self.length_scale_floor:g}"
        if self.noise != "white":
            label += f", noise={self.noise}"
        return label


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
    alpha: float = DEFAULT_JITTER[0]
    #: ``"exact"`` or ``"sparse"`` (SGPR on every training row, see :func:`fit_sparse`)
    kind: str = "exact"
    #: m, the number of inducing inputs of a sparse fit (None for an exact one)
    inducing: int | None = None
    #: variance (target units) added to every predictive variance: what a new run adds
    #: beyond the fit's own, fitted on validation runs
    #: (:func:`wheelgp.evaluate.models.with_validation_variance`)
    validation_variance: float = 0.0

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def kernel_(self) -> Kernel | None:
        return None if self.pipeline is None else self.pipeline[-1].kernel_

    @property
    def noise(self) -> str:
        """The residual model of the fit: ``run`` or ``white`` (``FitConfig.noise``)."""
        return self.config.noise

    @property
    def white_noise(self) -> float | None:
        """The fitted white-noise variance as a fraction of the training target's variance
        (the ``WhiteKernel`` noise levels summed); None for a failed or unfitted model, a
        kernel without white noise, or an unnormalised fit that keeps no training target.

        Where this falls to ~1e-5 the GP interpolates its training rows (the noise collapse
        of rows that come in runs); the tables report it per split."""
        if not self.ok or self.kernel_ is None:
            return None
        levels = [p.noise_level for p in _kernel_parts(self.kernel_) if isinstance(p, WhiteKernel)]
        if not levels:
            return None
        gp = self.pipeline[-1]
        value = float(sum(levels))
        if getattr(gp, "normalize_y", False):
            return value
        y = getattr(gp, "y_train_", None)
        variance = float(np.var(y)) if y is not None else 0.0
        return value / variance if variance > 0 else None

    @property
    def run_term_(self) -> RunTerm | None:
        """The fitted run term (:mod:`wheelgp.gp.runs`), None for white noise only."""
        return None if self.pipeline is None else getattr(self.pipeline[-1], "run_term_", None)

    @property
    def new_run_variance(self) -> float:
        """The run term's prior variance at a row of a new run, in target units (0 without
        one): what a prediction for a new run adds to the white-noise model's variance."""
        if self.pipeline is None:
            return 0.0
        return float(getattr(self.pipeline[-1], "new_run_variance", 0.0))

    def summary(self) -> dict:
        """JSON-ready description: fitted kernel, log-hyperparameters, LML, options, alpha."""
        out = {
            "status": self.status,
            "kind": self.kind,
            "inducing": self.inducing,
            "config": self.config.to_dict(),
            "n_train": self.n_train,
            "convergence_warnings": self.convergence_warnings,
            "alpha": self.alpha,
        }
        if self.ok:
            gp = self.pipeline[-1]
            out["kernel"] = str(gp.kernel_)
            out["theta"] = [float(v) for v in gp.kernel_.theta]
            out["n_hyperparameters"] = int(gp.kernel_.n_dims)
            # a sparse fit's value is the collapsed bound, a lower bound of the LML
            key = "bound" if self.kind == "sparse" else "log_marginal_likelihood"
            out[key] = float(gp.log_marginal_likelihood_value_)
            if self.run_term_ is not None:
                out["run_term"] = self.run_term_.to_dict()
                out["new_run_variance"] = self.new_run_variance
            if self.validation_variance:
                out["validation_variance"] = self.validation_variance
        return out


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


def _with_lower_bound(kernel: Kernel, floor, kinds, name: str, label: str, what: str) -> Kernel:
    """A copy of ``kernel`` with the ``name`` of every part of type ``kinds`` bounded by ``floor``.

    Raises the lower bound to ``floor`` and clips the starting value into the
    new bounds; fixed hyperparameters are left alone. ``floor=None`` returns an
    unchanged copy. ``label`` and ``what`` name the option and the kernel in
    the error a floor at or above the upper bound raises.
    """
    kernel = copy.deepcopy(kernel)
    if floor is None:
        return kernel
    for part in _kernel_parts(kernel):
        bounds = getattr(part, f"{name}_bounds", None)
        if not isinstance(part, kinds) or isinstance(bounds, str):  # "fixed"
            continue
        low, high = np.asarray(bounds, dtype=float).reshape(-1, 2)[0]
        if floor >= high:
            raise ValueError(f"{label} {floor:g} is not below the {what} upper bound {high:g}")
        low = max(float(low), float(floor))
        setattr(part, f"{name}_bounds", (low, float(high)))
        value = np.clip(np.asarray(getattr(part, name), dtype=float), low, high)
        setattr(part, name, float(value) if value.ndim == 0 else value)
    return kernel


def with_noise_floor(kernel: Kernel, floor: float | None) -> Kernel:
    """A copy of ``kernel`` whose ``WhiteKernel`` noise levels are bounded below by ``floor``.

    The starting noise level is raised to the floor when below it; a fixed
    noise level is left alone. ``floor=None`` returns an unchanged copy.
    """
    return _with_lower_bound(
        kernel, floor, WhiteKernel, "noise_level", "noise_floor", "WhiteKernel"
    )


def with_length_scale_floor(kernel: Kernel, floor: float | None) -> Kernel:
    """A copy of ``kernel`` whose RBF, Matern and rational-quadratic length scales are >= ``floor``.

    In units of the scaled inputs (the fit's ``input_scaling``). Starting values
    below the floor are raised to it; fixed length scales and periodic kernels
    (whose length scale is not a distance) are left alone (Matern is an RBF
    subclass). Rows of one run lie close together in every input, and a length
    scale much shorter than the spread between runs lets ML-II follow each
    run's own rows (docs/derived_inputs.md); the floor rules that out.
    ``floor=None`` returns an unchanged copy.
    """
    return _with_lower_bound(
        kernel, floor, RBF | RationalQuadratic, "length_scale", "length_scale_floor", "length-scale"
    )


def make_scaler(input_scaling: str):
    """The input transformer of a fit, fitted on the training rows it is given.

    ``standard`` (mean/std), ``robust`` (median/IQR), ``rank_gauss`` (each
    column through its empirical CDF to a standard normal, linear beyond the
    training range: :class:`RankGauss`) or ``none``.
    """
    if input_scaling == "standard":
        return StandardScaler()
    if input_scaling == "robust":
        return RobustScaler()
    if input_scaling == "rank_gauss":
        return RankGauss()
    if input_scaling == "none":
        return FunctionTransformer(None)
    raise ValueError(
        f"unknown input_scaling {input_scaling!r} (standard, robust, rank_gauss, none)"
    )


class RankGauss(QuantileTransformer):
    """Rank-Gauss inputs that keep their distances beyond the training range.

    Inside the range of the training rows: sklearn's
    ``QuantileTransformer(output_distribution="normal")`` with one quantile per
    training row (at most 1000), so new rows map through the training quantiles.
    That map is flat outside the range: every row past the largest training
    value goes to the same point (about 5.2), so a GP on such inputs predicts a
    run that leaves the training domain, or a series extrapolated past its last
    time, as if it sat at the edge, with the edge's small variance. Here the map
    continues linearly from each end, with the slope of standardisation
    (``tail_scale_``, the training standard deviation of each input): a row
    ``k`` standard deviations past the range is ``k`` further out in the
    transformed space too, as far as the ``standard`` transform would put it, and
    the GP's prediction there goes back to its prior as a distant row should.
    """

    def __init__(self):
        super().__init__(output_distribution="normal", n_quantiles=1000, subsample=None)

    def fit(self, X, y=None):
        self.n_quantiles = int(min(1000, max(len(X), 2)))
        super().fit(X, y)
        scale = np.std(np.asarray(X, dtype=float), axis=0)
        self.tail_scale_ = np.where(scale > 0, scale, 1.0)
        return self

    def transform(self, X):
        X = np.asarray(X, dtype=float)
        Z = super().transform(X)
        # the flat map's end values are where the tails start (sklearn's clip values)
        low, high = self.quantiles_[0], self.quantiles_[-1]
        beyond_high, beyond_low = X > high, X < low
        Z[beyond_high] += ((X - high) / self.tail_scale_)[beyond_high]
        Z[beyond_low] -= ((low - X) / self.tail_scale_)[beyond_low]
        return Z


def fit_gp(
    kernel,
    X: np.ndarray,
    y: np.ndarray,
    config: FitConfig = PROTOCOL,
    random_state=0,
    jitter: Sequence[float] = DEFAULT_JITTER,
    regressor: Callable[..., FastGaussianProcessRegressor] = FastGaussianProcessRegressor,
    runs: RowRuns | None = None,
) -> FittedGP:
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
    jitter : sequence of float
        the ``alpha`` ladder (:func:`fit_with_jitter`); pass
        ``jitter_from(alpha)`` to start at the alpha a search needed.
    regressor : callable
        the GP regressor class (or a factory taking its keyword arguments):
        :class:`~wheelgp.gp.likelihood.FastGaussianProcessRegressor`, or e.g.
        :class:`~wheelgp.gp.kriging.UniversalKrigingGPR` with a fixed basis.
    runs : RowRuns, optional
        the run and step of each row; needed when ``config.noise == "run"``.

    Returns
    -------
    FittedGP
        ``alpha`` is the rung that worked.
    """
    kernel = with_noise_floor(as_sklearn_kernel(kernel, X.shape[1]), config.noise_floor)
    kernel = with_length_scale_floor(kernel, config.length_scale_floor)
    extra, fit_params = _run_options(config, runs, len(y))

    def make(alpha):
        gp = regressor(
            kernel=kernel,
            alpha=alpha,
            normalize_y=config.normalize_y,
            n_restarts_optimizer=config.n_restarts,
            random_state=random_state,
            **extra,
        )
        return Pipeline([("scale", make_scaler(config.input_scaling)), ("gp", gp)])

    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ConvergenceWarning)
        # a singular covariance at some hyperparameters is a property of the
        # candidate, not a bug: record it so tuning and tables can say so
        pipeline, alpha, message = fit_with_jitter(make, X, y, jitter, fit_params=fit_params)
    status = "ok" if pipeline is not None else f"failed: {message}"
    seconds = time.perf_counter() - start
    n_warnings = sum(issubclass(w.category, ConvergenceWarning) for w in caught)
    used = alpha if pipeline is not None else float(jitter[-1])
    return FittedGP(pipeline, config, len(y), seconds, n_warnings, status, alpha=used)


def fit_sparse(
    kernel,
    X: np.ndarray,
    y: np.ndarray,
    config: FitConfig,
    sparse: Mapping,
    random_state=0,
    scaler=None,
    runs: RowRuns | None = None,
    run_term: RunTerm | None = None,
) -> FittedGP:
    """A sparse GP (SGPR, :mod:`wheelgp.sparse`) on every row of (X, y).

    ``kernel`` (an sklearn kernel or ``KernelExpr``) is the start, typically an
    exact fit on a subsample (its hyperparameters and bounds); ``config``
    gives the input scaling and target normalisation (``noise_floor`` is
    already in the start's bounds; restarts are not used). Inducing inputs,
    their optimisation and the number of L-BFGS-B iterations come from the
    ``sparse`` settings (see ``DEFAULT_EVALUATION_SETTINGS``). ``scaler``: an
    input transformer already fitted with the start (its length scales then
    mean what they meant there); None fits a new one on (X, y). With
    ``config.noise == "run"`` the noise is block-diagonal over ``runs``
    (:mod:`wheelgp.sparse.blocknoise`), its run term started at ``run_term``
    (the exact start's fitted one; None: the default start). A numerical
    failure is returned as a failed fit, not raised.

    Returns
    -------
    FittedGP with ``kind="sparse"`` and ``inducing`` = m.
    """
    from wheelgp.sparse import SparseGPRegressor

    m = min(int(sparse["inducing"]), len(y))
    extra, fit_params = _run_options(config, runs, len(y))
    if extra and run_term is not None:
        extra["run_term"] = run_term
    gp = SparseGPRegressor(
        kernel=as_sklearn_kernel(kernel, X.shape[1]),
        n_inducing=m,
        optimize_inducing=sparse["optimize_inducing"],
        max_iter=sparse["max_iter"],
        jitter=sparse["jitter"],
        normalize_y=config.normalize_y,
        random_state=random_state,
        **extra,
    )
    begin = time.perf_counter()
    try:
        if scaler is None:
            pipeline = Pipeline([("scale", make_scaler(config.input_scaling)), ("gp", gp)])
            pipeline.fit(X, y, **fit_params)
        else:
            # a fitted scaler and a fitted GP make a fitted pipeline (predict needs no fit)
            own = {k.removeprefix("gp__"): v for k, v in fit_params.items()}
            pipeline = Pipeline([("scale", scaler), ("gp", gp.fit(scaler.transform(X), y, **own))])
        status = "ok"
    except NUMERICAL_ERRORS as error:
        pipeline, status = None, f"failed: {type(error).__name__}: {error}"
    seconds = time.perf_counter() - begin
    info = {} if pipeline is None else {"bound_evaluations": int(gp.n_evaluations_)}
    return FittedGP(
        pipeline, config, len(y), seconds, status=status, info=info, kind="sparse", inducing=m
    )


def _run_options(config: FitConfig, runs: RowRuns | None, n_rows: int) -> tuple[dict, dict]:
    """``(regressor keyword arguments, pipeline fit parameters)`` of ``config.noise``."""
    if config.noise == "white":
        return {}, {}
    if config.noise != "run":
        raise ValueError(f"unknown noise model {config.noise!r} ({', '.join(NOISE_MODELS)})")
    if runs is None:
        raise ValueError("noise: run needs the run_id and step of every training row")
    if len(runs) != n_rows:
        raise ValueError(f"noise: run: {n_rows} rows but {len(runs)} run ids")
    return {"run_term": RunTerm()}, runs.fit_params()


def predict_gp(model: FittedGP, X: np.ndarray, chunk: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """Predictive mean and std (observation noise and ``validation_variance`` included),
    ``chunk`` rows at a time."""
    if not model.ok:
        raise ValueError(f"cannot predict with a failed fit ({model.status})")
    means, stds = [], []
    for start in range(0, X.shape[0], chunk):
        mean, std = model.pipeline.predict(X[start : start + chunk], return_std=True)
        means.append(mean)
        stds.append(std)
    mean, std = np.concatenate(means), np.concatenate(stds)
    if model.validation_variance:
        std = np.sqrt(std**2 + model.validation_variance)
    # sklearn clips the predictive variance at 0; a zero std has no density
    return mean, np.maximum(std, 1e-12)
