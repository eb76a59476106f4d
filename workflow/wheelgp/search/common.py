"""What every search method shares: settings, data preparation, candidate fits, the trace.

A *candidate* is a kernel expression fitted by maximum marginal likelihood
(ML-II, L-BFGS-B) on the search's training rows, then scored: log marginal
likelihood, BIC, AIC (all on the normalised target, ``normalize_y=True``)
and RMSE on the validation set in the target's own units.

Candidates run in parallel worker processes, each pinned to ``blas_threads``
BLAS threads (default 1): on two cores two one-thread fits finish sooner
than the same fits one after the other with two BLAS threads each, and
workers that inherited a multi-threaded BLAS would oversubscribe the cores.
Every fit also runs under the same thread count when ``n_jobs=1``, so a
trace does not depend on ``n_jobs`` (floating-point sums in BLAS depend on
the thread count).
"""

from __future__ import annotations

import itertools
import json
import logging
import math
import time
import warnings
import zlib
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
import scipy.optimize
from joblib import Parallel, delayed
from sklearn.exceptions import ConvergenceWarning
from threadpoolctl import threadpool_limits

from wheelgp.gp import FastGaussianProcessRegressor, aic, bic
from wheelgp.kernels import BASE_KERNELS, Base, KernelExpr, Sum, base_kernel_name

#: Settings every method accepts, with their defaults.
COMMON_SETTINGS = {
    "subsample": 600,  # training rows the search uses (seeded random subset)
    "n_jobs": 2,  # candidate fits in parallel worker processes
    "blas_threads": 1,  # BLAS threads per candidate fit
    "restarts": 1,  # extra optimiser starts from random hyperparameters
    "max_iter": 100,  # L-BFGS-B iterations per start
    "jitter": [1e-10, 1e-6, 1e-3],  # alpha added to K's diagonal, tried in turn
}

#: Columns of every trace, in order; methods may add their own after these.
TRACE_COLUMNS = [
    "step",
    "candidate",
    "expression",
    "n_hyperparameters",
    "log_marginal_likelihood",
    "bic",
    "aic",
    "val_rmse",
    "n_train",
    "alpha",
    "status",
    "message",
    "chosen",
    "kernel_json",
    "fit_seconds",
]

SEARCH_BASES = tuple(b for b in BASE_KERNELS if b != "White")


def resolve_settings(method: str, defaults: dict, settings: dict | None) -> dict:
    """Defaults overridden by ``settings``; an unknown key is an error naming it."""
    out = {k: (list(v) if isinstance(v, list) else v) for k, v in defaults.items()}
    for key, value in (settings or {}).items():
        if key not in defaults:
            raise ValueError(
                f"search method {method!r}: unknown setting {key!r}; "
                f"known settings: {', '.join(sorted(defaults))}"
            )
        out[key] = value
    if int(out["subsample"]) < 2:
        raise ValueError(f"search method {method!r}: setting 'subsample' must be at least 2")
    if "base_kernels" in out:
        out["base_kernels"] = [base_kernel_name(b) for b in out["base_kernels"]]
    return out


def make_logger(log):
    """``log`` may be None (silent), a callable taking a line, or a ``logging.Logger``."""
    if log is None:
        return lambda line: None
    if isinstance(log, logging.Logger):
        return log.info
    return log


# --------------------------------------------------------------------------- data
@dataclass
class SearchData:
    """Standardised training subsample and validation set.

    ``X`` is standardised with the mean and standard deviation of the training
    subsample (the chosen kernel's hyperparameters refer to these units);
    ``y`` stays in its own units and every GP uses ``normalize_y=True``.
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

    @property
    def n(self) -> int:
        return len(self.y)

    @property
    def n_features(self) -> int:
        return self.X.shape[1]


def prepare_data(X_train, y_train, X_val, y_val, subsample: int, random_state: int) -> SearchData:
    X_train = _as_2d(X_train, "X_train")
    X_val = _as_2d(X_val, "X_val")
    y_train = _as_1d(y_train, "y_train", len(X_train))
    y_val = _as_1d(y_val, "y_val", len(X_val))
    if X_train.shape[1] != X_val.shape[1]:
        raise ValueError(f"X_train has {X_train.shape[1]} columns but X_val has {X_val.shape[1]}")
    n = len(X_train)
    rng = np.random.default_rng(random_state)
    if n > subsample:
        rows = np.sort(rng.choice(n, size=int(subsample), replace=False))
    else:
        rows = np.arange(n)
    X, y = X_train[rows], y_train[rows]
    mean = X.mean(axis=0)
    scale = X.std(axis=0)
    scale[scale == 0] = 1.0  # a constant column stays constant (zero) instead of NaN
    return SearchData(
        (X - mean) / scale, y, (X_val - mean) / scale, y_val, mean, scale, rows, n, random_state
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


# --------------------------------------------------------------------------- candidates
def summand(name: str, dim: int | None = None) -> KernelExpr:
    """A search term with its own amplitude: ``Constant × B`` (``Constant`` alone stays)."""
    if name == "Constant":
        return Base("Constant")
    if name == "White":
        return Base("White")
    return Base("Constant") * Base(name, dim)


def is_white(term: KernelExpr) -> bool:
    return isinstance(term, Base) and term.name == "White" and term.dim is None


def white_of(expr: KernelExpr | None) -> KernelExpr:
    """The (fitted) White summand of ``expr``, or a new one."""
    for t in expr.summands() if expr is not None else []:
        if is_white(t):
            return t
    return Base("White")


def with_white(terms: list[KernelExpr], white: KernelExpr | None = None) -> KernelExpr:
    """Sum of ``terms`` plus a White noise term; the null model ``White`` if no terms.

    ``white`` is the noise term to reuse (with its fitted level), default a new one.
    """
    terms = [t for t in terms if not is_white(t)]
    white = Base("White") if white is None else white
    return Sum([*terms, white]) if terms else white


def candidate_seed(random_state: int, key: str, salt: str = "") -> int:
    """Seed of one candidate's restarts, from the search seed and the candidate itself,
    so results do not depend on evaluation order or on ``n_jobs``."""
    seq = np.random.SeedSequence([int(random_state), zlib.crc32((salt + key).encode())])
    return int(seq.generate_state(1)[0])


def new_parameter_mask(expr: KernelExpr, n_features: int) -> np.ndarray:
    """True for theta entries of base kernels without fitted values (``params is None``)."""
    mask = []
    for base in expr.bases():
        k = base.to_sklearn(n_features).n_dims
        mask.extend([base.params is None] * k)
    return np.asarray(mask, dtype=bool)


def periodogram_period(x, y) -> float | None:
    """Period (units of x) of the Lomb-Scargle periodogram's peak of y against x.

    Periodic kernels' likelihoods are multimodal in the period; one optimiser
    start at the periodogram's peak finds the right basin where random starts
    mostly do not. Periods searched: 1/50 of the range of x to the range.
    """
    from scipy.signal import lombscargle

    x = np.asarray(x, dtype=float)
    span = float(x.max() - x.min())
    if span <= 0 or len(x) < 8:
        return None
    periods = np.geomspace(span / 50.0, span, 200)
    power = lombscargle(x, y - y.mean(), 2.0 * np.pi / periods)
    return float(periods[int(np.argmax(power))])


def periodic_starts(expr: KernelExpr, X, y) -> dict[int, float]:
    """theta index -> log periodogram period, for each new one-input Periodic kernel."""
    out, i = {}, 0
    n_features = X.shape[1]
    for base in expr.bases():
        k = base.to_sklearn(n_features).n_dims
        if base.name == "Periodic" and base.params is None and "periodicity" not in base.bounds:
            column = base.dim if base.dim is not None else (0 if n_features == 1 else None)
            if column is not None:
                period = periodogram_period(X[:, column], y)
                if period is not None:
                    out[i + 1] = math.log(period)  # theta order: length_scale, periodicity
        i += k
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
        rng = np.random.default_rng(self.seed)
        mask = self.mask if self.mask is not None and self.mask.any() else None
        starts = [np.asarray(initial_theta, float)]
        if self.period_starts:
            start = starts[0].copy()
            for index, log_period in self.period_starts.items():
                start[index] = np.clip(log_period, bounds[index, 0], bounds[index, 1])
            starts.append(start)
        starts.extend(np.clip(t, bounds[:, 0], bounds[:, 1]) for t in self.extra_starts)
        for _ in range(int(self.restarts)):
            step = rng.normal(size=len(initial_theta))
            if mask is not None:
                step = np.where(mask, step, 0.0)
            starts.append(np.clip(initial_theta + step, bounds[:, 0], bounds[:, 1]))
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


@dataclass
class FitResult:
    expr: KernelExpr
    row: dict
    residuals: np.ndarray | None = None
    extra: dict = field(default_factory=dict)


def fit_candidate(
    expr: KernelExpr,
    X,
    y,
    X_val,
    y_val,
    *,
    restarts: int,
    seed: int,
    max_iter: int,
    jitter: list,
    blas_threads: int,
    optimize: bool = True,
    fresh_start: bool = False,
) -> FitResult:
    """Fit one candidate; never raises for numerical failure.

    Tries ``alpha`` = each of ``jitter`` in turn (a larger diagonal jitter rescues
    kernels whose K is numerically singular, e.g. a periodic kernel on several
    inputs), then records ``status="failed"`` with the error message.
    """
    t0 = time.perf_counter()
    n_features = X.shape[1]
    mask = new_parameter_mask(expr, n_features)
    period_starts = periodic_starts(expr, X, y) if optimize else {}
    extra_starts = []
    if optimize and fresh_start and not mask.all():
        # also start from scratch (defaults, periodogram periods): inherited values
        # can hold a candidate in its parent's basin when the new structure wants another
        fresh = expr.unfitted()
        theta = fresh.to_sklearn(n_features).theta
        for index, log_period in periodic_starts(fresh, X, y).items():
            theta[index] = log_period
        extra_starts.append(theta)
    k = int(expr.to_sklearn(n_features).n_dims)
    row = {
        "expression": str(expr),
        "n_hyperparameters": k,
        "log_marginal_likelihood": np.nan,
        "bic": np.nan,
        "aic": np.nan,
        "val_rmse": np.nan,
        "n_train": len(y),
        "alpha": np.nan,
        "status": "failed",
        "message": "",
        "kernel_json": "",
    }
    message = ""
    with threadpool_limits(limits=int(blas_threads), user_api="blas"), warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        for alpha in jitter:
            optimizer = (
                RestartingLBFGS(restarts, seed, mask, max_iter, period_starts, extra_starts)
                if optimize
                else None
            )
            gpr = FastGaussianProcessRegressor(
                expr.to_sklearn(n_features),
                alpha=float(alpha),
                normalize_y=True,
                optimizer=optimizer,
            )
            try:
                with np.errstate(all="ignore"):
                    gpr.fit(X, y)
                    lml = float(gpr.log_marginal_likelihood_value_)
                    pred = gpr.predict(X_val)
                if not (np.isfinite(lml) and np.all(np.isfinite(pred))):
                    raise FloatingPointError("non-finite likelihood or prediction")
            except (np.linalg.LinAlgError, ValueError, FloatingPointError) as err:
                message = f"alpha={alpha:g}: {type(err).__name__}: {str(err)[:200]}"
                continue
            fitted = KernelExpr.from_sklearn(gpr.kernel_)
            residuals = y_val - pred
            row.update(
                log_marginal_likelihood=lml,
                bic=bic(lml, k, len(y)),
                aic=aic(lml, k),
                val_rmse=float(np.sqrt(np.mean(residuals**2))),
                alpha=float(alpha),
                status="ok",
                message=message,
                kernel_json=json.dumps(fitted.to_json(), sort_keys=True),
            )
            row["fit_seconds"] = time.perf_counter() - t0
            return FitResult(fitted, row, residuals)
    row["message"] = message
    row["fit_seconds"] = time.perf_counter() - t0
    return FitResult(expr, row, None)


def _fit_task(args):
    expr, data, kwargs = args
    X, y, X_val, y_val = data
    return fit_candidate(expr, X, y, X_val, y_val, **kwargs)


class CandidateRunner:
    """Fits batches of candidates (in parallel), numbers them and logs one line each."""

    def __init__(self, method, data: SearchData, settings, random_state, log, criterion="bic"):
        self.method = method
        self.data = data
        self.settings = settings
        self.random_state = random_state
        self.log = make_logger(log)
        self.criterion = criterion
        self.rows: list[dict] = []
        self.n_jobs = max(1, int(settings["n_jobs"]))
        self._parallel = None

    def __enter__(self):
        if self.n_jobs > 1:
            self._parallel = Parallel(n_jobs=self.n_jobs, backend="loky", return_as="generator")
            self._parallel.__enter__()
        return self

    def __exit__(self, *exc):
        if self._parallel is not None:
            self._parallel.__exit__(*exc)
            self._parallel = None

    def fit(
        self,
        exprs: list[KernelExpr],
        step: int,
        *,
        restarts: int | None = None,
        X=None,
        y=None,
        salt: str = "",
        extra: list[dict] | None = None,
        record: bool = True,
        optimize: bool = True,
    ) -> list[FitResult]:
        fresh_start = bool(self.settings.get("fresh_start", False))
        """Fit ``exprs`` (on the search data, or on ``X, y`` if given) and trace them."""
        d = self.data
        X = d.X if X is None else X
        y = d.y if y is None else y
        restarts = self.settings["restarts"] if restarts is None else restarts
        exprs = [e.canonical() for e in exprs]
        tasks = []
        for expr in exprs:
            kwargs = dict(
                restarts=int(restarts),
                seed=candidate_seed(self.random_state, expr.key, salt),
                max_iter=int(self.settings["max_iter"]),
                jitter=list(self.settings["jitter"]),
                blas_threads=int(self.settings["blas_threads"]),
                optimize=optimize,
                fresh_start=fresh_start,
            )
            tasks.append((expr, (X, y, d.X_val, d.y_val), kwargs))
        if self._parallel is not None and len(tasks) > 1:
            results_iter = self._parallel(delayed(_fit_task)(t) for t in tasks)
        else:
            results_iter = (_fit_task(t) for t in tasks)
        results = []
        for i, res in enumerate(results_iter):
            res.row["step"] = step
            if extra is not None:
                res.row.update(extra[i])
            if record:
                res.row["candidate"] = len(self.rows)
                res.row["chosen"] = False
                self.rows.append(res.row)
                self._log_row(res.row)
            results.append(res)
        return results

    def add_row(self, row: dict):
        """Record a row that is not a GP fit (e.g. a kernel-function score)."""
        row = {"candidate": len(self.rows), "chosen": False, "fit_seconds": 0.0, **row}
        self.rows.append(row)

    def _log_row(self, row):
        score = row.get(self.criterion, np.nan)
        extra = "" if row["status"] == "ok" else f" [{row['message'][:80]}]"
        self.log(
            f"[{self.method}] step {row['step']} #{row['candidate']} {row['expression']}: "
            f"{self.criterion.upper()}={score:.2f} val_rmse={row['val_rmse']:.4g} "
            f"k={row['n_hyperparameters']} ({row['fit_seconds']:.1f} s) {row['status']}{extra}"
        )

    def mark_chosen(self, candidate: int):
        self.rows[candidate]["chosen"] = True

    def trace(self) -> pd.DataFrame:
        df = pd.DataFrame(self.rows)
        extra = [c for c in df.columns if c not in TRACE_COLUMNS]
        for c in TRACE_COLUMNS:
            if c not in df.columns:
                df[c] = np.nan
        # timing last, so result tables compare equal with it dropped
        cols = [c for c in TRACE_COLUMNS if c != "fit_seconds"] + extra + ["fit_seconds"]
        df = df[cols]
        df["fit_seconds"] = df["fit_seconds"].astype(float)
        return df.reset_index(drop=True)


def criterion_value(row: dict, criterion: str) -> float:
    """The row's criterion, +inf for a failed fit (so any working candidate beats it)."""
    value = row.get(criterion, np.nan)
    return math.inf if row["status"] != "ok" or not np.isfinite(value) else float(value)


def best_by_criterion(results, criterion: str):
    """The fitted candidate with the lowest criterion; ties go to the earlier candidate."""
    return min(results, key=lambda r: (criterion_value(r.row, criterion), r.row["candidate"]))


def subsets_up_to(items: list, max_size: int):
    """Non-empty subsets of ``items`` of at most ``max_size`` elements, in a fixed order."""
    for size in range(1, max_size + 1):
        yield from itertools.combinations(range(len(items)), size)
