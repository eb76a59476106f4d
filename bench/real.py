"""The kernel search on real public data, as a new user would run it.

``python -m bench.real [--data co2 sunspots diabetes star98]
[--methods compositional greedy_bic] [--folds 5] [--seed 0] [--out rows.csv]``

Every data set ships inside a Python package, so nothing is downloaded:

* ``co2``: monthly mean CO2 at Mauna Loa, 1958-2001 (526 months; statsmodels'
  weekly series averaged per month, the few empty months filled forward):
  a smooth trend, a yearly cycle and noise;
* ``sunspots``: yearly sunspot numbers 1700-2008 (309 years, statsmodels): a
  quasi-periodic cycle of about 11 years with changing amplitude;
* ``diabetes``: disease progression from 10 standardised inputs, 442 patients
  (scikit-learn);
* ``star98``: the share of pupils above the national maths median in 303
  Californian school districts from 12 district statistics (statsmodels).

The two series are extrapolated: every model is fitted on the first 90 % and
scored on the last 10 % (RMSE, NLPD, 95 % coverage). The two tables are
scored by ``--folds``-fold cross-validation (seeded folds; MSE, SMSE = MSE /
variance of the target, NLPD), every row predicted once, out of fold.

Models: each search method as :class:`wheelgp.search.KernelSearchRegressor`
with its defaults (``--methods``); the plain GP a user would write
(``C·SE + White`` on one input, ``C·SE-ARD + White`` on several; ML-II with
two restarts); for ``co2`` the hand-built kernel of Rasmussen & Williams
(2006, section 5.4.3: long SE trend, SE × Periodic(1 year), RQ, short SE and
White noise), fitted by ML-II from their values; and, on the tables, tuned-free
gradient-boosted trees and ridge regression as the non-GP peers.

Each model's difference to the plain GP comes with a 95 % paired bootstrap
interval (rows resampled on the tables; blocks of ``--block`` consecutive
points on the series, whose errors are correlated): a model beats the plain GP
only where the interval lies below zero.

statsmodels is a benchmark-only dependency (``bench/requirements.txt``);
without it the two statsmodels sets are skipped with a message.
"""

from __future__ import annotations

import argparse
import time
import warnings
from collections.abc import Callable

import numpy as np
import pandas as pd
from sklearn.exceptions import ConvergenceWarning
from threadpoolctl import threadpool_limits

from wheelgp.evaluate.metrics import rmse

SERIES = ("co2", "sunspots")
TABLES = ("diabetes", "star98")
STAR98_INPUTS = (
    "LOWINC",
    "PERASIAN",
    "PERBLACK",
    "PERHISP",
    "PERMINTE",
    "AVYRSEXP",
    "AVSALK",
    "PERSPENK",
    "PTRATIO",
    "PCTAF",
    "PCTCHRT",
    "PCTYRRND",
)


# --------------------------------------------------------------------------- data
def load(name: str) -> tuple[np.ndarray, np.ndarray]:
    """``(X, y)`` of one data set (series: X is the time in years, ordered)."""
    if name not in SERIES + TABLES:
        raise ValueError(f"unknown data set {name!r} (known: {', '.join(SERIES + TABLES)})")
    if name == "diabetes":
        from sklearn.datasets import load_diabetes

        data = load_diabetes()
        return np.asarray(data.data, float), np.asarray(data.target, float)
    try:
        import statsmodels.datasets as sm_data
    except ImportError as error:
        raise LookupError(
            f"data set {name!r} needs statsmodels (pip install -r bench/requirements.txt)"
        ) from error
    if name == "co2":
        weekly = sm_data.co2.load_pandas().data["co2"]
        monthly = weekly.resample("MS").mean().ffill()
        t = monthly.index.year + (monthly.index.month - 1) / 12
        return np.asarray(t, float)[:, None], monthly.to_numpy(float)
    if name == "sunspots":
        frame = sm_data.sunspots.load_pandas().data
        return frame[["YEAR"]].to_numpy(float), frame["SUNACTIVITY"].to_numpy(float)
    data = sm_data.star98.load_pandas()
    above, below = data.endog["NABOVE"], data.endog["NBELOW"]
    share = (above / (above + below)).to_numpy(float)
    return data.exog[list(STAR98_INPUTS)].to_numpy(float), share


# --------------------------------------------------------------------------- models
def rasmussen_co2_kernel():
    """Rasmussen & Williams' (2006, eq. 5.15-5.19) Mauna Loa kernel, their values as start."""
    from sklearn.gaussian_process.kernels import RBF, ExpSineSquared, RationalQuadratic, WhiteKernel
    from sklearn.gaussian_process.kernels import ConstantKernel as C

    trend = C(66.0**2) * RBF(67.0)
    seasonal = C(2.4**2) * RBF(90.0) * ExpSineSquared(1.3, 1.0, periodicity_bounds="fixed")
    medium = C(0.66**2) * RationalQuadratic(1.2, 0.78)
    noise = C(0.18**2) * RBF(0.134) + WhiteKernel(0.19**2)
    return trend + seasonal + medium + noise


def _plain_gp(X, y, seed):
    from wheelgp.evaluate.models import basic_kernel
    from wheelgp.gp.fit import FitConfig, fit_gp

    config = FitConfig(n_restarts=2)
    return fit_gp(basic_kernel(X.shape[1], ard=X.shape[1] > 1), X, y, config, seed)


class _ExpertGP:
    """Rasmussen & Williams' protocol: inputs in years, the training mean subtracted, the
    amplitudes in ppm (no target scaling), ML-II from their values."""

    def __init__(self, X, y, seed):
        from wheelgp.gp.fit import FitConfig, fit_gp

        self.offset = float(np.mean(y))
        config = FitConfig(input_scaling="none", normalize_y=False)
        fitted = fit_gp(rasmussen_co2_kernel(), X, y - self.offset, config, seed)
        self.gp = _GPModel(fitted, "Rasmussen-Williams")

    def predict(self, X):
        mean, std = self.gp.predict(X)
        return mean + self.offset, std

    def describe(self):
        return self.gp.describe()


class _GPModel:
    """A fitted wheelgp evaluation GP behind ``predict(X) -> (mean, std)``."""

    def __init__(self, fitted, label):
        if not fitted.ok:
            raise RuntimeError(f"{label}: the fit failed ({fitted.status})")
        self.fitted, self.label = fitted, label

    def predict(self, X):
        from wheelgp.gp.fit import predict_gp

        return predict_gp(self.fitted, X)

    def describe(self):
        return str(self.fitted.pipeline[-1].kernel_)


class _SearchModel:
    def __init__(self, method, X, y, seed):
        from wheelgp.search import KernelSearchRegressor

        self.model = KernelSearchRegressor(method=method, random_state=seed).fit(X, y)

    def predict(self, X):
        return self.model.predict(X, return_std=True)

    def describe(self):
        return str(self.model.expression_)


class _PointModel:
    """A non-GP peer; its predictive std is its training-residual RMSE (for NLPD only)."""

    def __init__(self, estimator, X, y):
        self.estimator = estimator.fit(X, y)
        self.std = rmse(y, self.estimator.predict(X))

    def predict(self, X):
        return self.estimator.predict(X), np.full(len(X), max(self.std, 1e-12))

    def describe(self):
        return type(self.estimator).__name__


def model_factories(name: str, methods) -> dict[str, Callable]:
    """``label -> fit(X, y, seed)`` for the models compared on data set ``name``."""
    factories: dict[str, Callable] = {
        "plain GP": lambda X, y, s: _GPModel(_plain_gp(X, y, s), "plain GP"),
    }
    for method in methods:
        factories[method] = lambda X, y, s, m=method: _SearchModel(m, X, y, s)
    if name == "co2":
        factories["Rasmussen-Williams"] = _ExpertGP
    if name in TABLES:
        from sklearn.ensemble import HistGradientBoostingRegressor
        from sklearn.linear_model import RidgeCV
        from sklearn.pipeline import make_pipeline
        from sklearn.preprocessing import StandardScaler

        factories["hgb"] = lambda X, y, s: _PointModel(
            HistGradientBoostingRegressor(random_state=s), X, y
        )
        factories["ridge"] = lambda X, y, s: _PointModel(
            make_pipeline(StandardScaler(), RidgeCV(alphas=np.logspace(-3, 3, 13))), X, y
        )
    return factories


# --------------------------------------------------------------------------- protocol
def splits(name: str, n: int, folds: int, seed: int):
    """``[(train rows, test rows)]``: the last 10 % of a series, or seeded k folds."""
    if name in SERIES:
        cut = n - n // 10
        return [(np.arange(cut), np.arange(cut, n))]
    order = np.random.default_rng(seed).permutation(n)
    return [
        (np.sort(np.setdiff1d(order, part)), np.sort(part)) for part in np.array_split(order, folds)
    ]


def run_data_set(
    name: str, methods, folds: int = 5, seed: int = 0, block: int = 6, log=print, data=None
):
    """Fit every model on every split of ``name``; returns (rows, out-of-fold predictions).

    ``data``: ``(X, y)`` instead of the data set's own rows (the tests use a subset).
    """
    X, y = load(name) if data is None else data
    parts = splits(name, len(y), folds, seed)
    tested = np.concatenate([test for _, test in parts])
    predictions, rows = {}, []
    for label, factory in model_factories(name, methods).items():
        mean, std = np.full(len(y), np.nan), np.full(len(y), np.nan)
        start, described = time.perf_counter(), []
        try:
            for train, test in parts:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", ConvergenceWarning)
                    model = factory(X[train], y[train], seed)
                mean[test], std[test] = model.predict(X[test])
                described.append(model.describe())
            status = "ok"
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as error:
            status = f"failed: {error}"
        seconds = time.perf_counter() - start
        predictions[label] = (mean[tested], std[tested])
        rows.append(
            {
                "data": name,
                "model": label,
                "status": status,
                "seconds": seconds,
                "kernel": described[0] if described else "",
            }
        )
        log(f"{name:9s} {label:20s} {seconds:7.1f} s  {status}  {rows[-1]['kernel'][:100]}")
    y_test = y[tested]
    groups = _groups(name, tested, block)
    return _score(rows, predictions, y_test, groups), predictions


def _groups(name, tested, block):
    """Bootstrap groups: each row (tables) or ``block`` consecutive points (series)."""
    if name in SERIES:
        return np.arange(len(tested)) // max(1, int(block))
    return np.arange(len(tested))


def _score(rows, predictions, y, groups):
    from wheelgp.evaluate.intervals import difference_intervals, metric_intervals

    reference = predictions["plain GP"]
    compare = bool(np.all(np.isfinite(reference[0])))  # the plain GP itself may have failed
    variance = float(np.var(y))
    out = []
    for row in rows:
        if row["status"] != "ok":
            out.append(row)
            continue
        mean, std = predictions[row["model"]]
        metrics = metric_intervals(y, mean, std, groups).set_index("metric")
        row = {**row}
        for metric in ("rmse", "nlpd", "coverage95"):
            row[metric] = float(metrics.loc[metric, "value"])
        row["mse"] = row["rmse"] ** 2
        row["smse"] = row["mse"] / variance
        if compare and row["model"] != "plain GP":
            diff = difference_intervals(y, (mean, std), reference, groups).set_index("metric")
            for metric in ("rmse", "nlpd"):
                value, low, high = diff.loc[metric, ["value", "low", "high"]]
                row[f"{metric}_vs_plain"] = float(value)
                row[f"{metric}_vs_plain_low"] = float(low)
                row[f"{metric}_vs_plain_high"] = float(high)
        out.append(row)
    return out


def verdict(row) -> str:
    """``better``/``worse``/``not resolved`` on RMSE and NLPD against the plain GP."""
    words = []
    for metric in ("rmse", "nlpd"):
        low, high = row.get(f"{metric}_vs_plain_low"), row.get(f"{metric}_vs_plain_high")
        if low is None or not np.isfinite(low):
            continue
        word = "lower" if high < 0 else "higher" if low > 0 else "not resolved"
        words.append(f"{metric.upper()} {word}")
    return ", ".join(words)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m bench.real", description=__doc__)
    parser.add_argument("--data", nargs="+", default=list(SERIES + TABLES))
    parser.add_argument("--methods", nargs="*", default=["compositional", "greedy_bic"])
    parser.add_argument("--folds", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--block", type=int, default=6, help="bootstrap block on the series")
    parser.add_argument("--out", help="CSV of every row")
    parser.add_argument(
        "--threads", type=int, default=1, help="BLAS/OpenMP threads of this process's fits"
    )
    args = parser.parse_args(argv)
    rows = []
    with threadpool_limits(limits=args.threads):
        for name in args.data:
            try:
                found, _ = run_data_set(name, args.methods, args.folds, args.seed, args.block)
            except LookupError as error:
                print(f"{name}: skipped ({error})")
                continue
            rows += found
    frame = pd.DataFrame(rows)
    frame["verdict vs plain GP"] = [verdict(r) for r in rows]
    columns = ["data", "model", "rmse", "smse", "nlpd", "coverage95", "verdict vs plain GP"]
    columns += ["seconds", "status"]
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(frame[[c for c in columns if c in frame]].to_string(index=False, float_format="%.4g"))
    if args.out:
        frame.to_csv(args.out, index=False)


if __name__ == "__main__":
    main()
