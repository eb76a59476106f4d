"""By-run (cluster) bootstrap intervals for test metrics and paired model differences.

The rows of one run are 151 steps of one trajectory, strongly correlated, so
the unit that is independent is the *run*, not the row. The bootstrap here
resamples whole test runs with replacement: a resample is a vector of run
weights ``w`` (how often each run was drawn, summing to the number of runs),
and every metric is a function of per-run sums weighted by ``w``:

.. math::
    \\mathrm{RMSE}(w) = \\sqrt{\\frac{\\sum_r w_r\\, \\mathrm{SSE}_r}{\\sum_r w_r n_r}},\\qquad
    R^2(w) = 1 - \\frac{\\sum_r w_r \\mathrm{SSE}_r}
                     {\\sum_r w_r S_{yy,r} - (\\sum_r w_r S_{y,r})^2 / \\sum_r w_r n_r}

(MAE, NLPD and coverage are weighted means of per-row terms in the same
way). So the rows are summarised once (:func:`run_sums`) and ``B``
resamples cost one ``(B, runs) @ (runs, statistics)`` product: a few
milliseconds for thousands of resamples.

Paired differences (model A minus model B) use the *same* run weights for
both models, so the run-to-run variation the two share (a hard test run is
hard for every model) cancels; the difference of a model with itself is
exactly zero in every resample. One model beats another on a lower-is-better
metric only when the whole interval of the difference lies below zero.

Intervals are percentile intervals of ``n_resamples`` resamples drawn with
``numpy.random.default_rng(seed)``; the same runs (sorted by id), seed and
``n_resamples`` give the same weights for every model and every caller. With
fewer than :data:`MIN_RUNS` test runs the bootstrap cannot see between-run
variation at all, and the interval is NaN rather than a false point. With a
handful of runs (under about 10) percentile intervals are too narrow: read
them as a lower bound on the uncertainty.

Any stage can call :class:`RunBootstrap` (several models on the same test
rows) or the one-shot :func:`metric_intervals` / :func:`difference_intervals`
with ``(y, mean, std, run_id)`` arrays.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from statistics import NormalDist

import numpy as np
import pandas as pd

from wheelgp.evaluate.compare import (
    INTERVAL_LEVEL,
    N_RESAMPLES,
    bootstrap_weights,
    percentile_interval,
)
from wheelgp.evaluate.metrics import log_predictive_density

#: Nominal probabilities of the central predictive intervals whose coverage is measured.
COVERAGE_LEVELS = (0.5, 0.8, 0.9, 0.95, 0.99)
#: Metrics in table order; ``coverage95`` is one of the coverage columns.
POINT_METRICS = ("rmse", "mae", "r2", "nlpd")
#: Metrics where lower is better (a negative difference is an improvement).
LOWER_IS_BETTER = ("rmse", "mae", "nlpd")


def coverage_name(level: float) -> str:
    """``coverage95`` for 0.95, ``coverage50`` for 0.5, ``coverage99.5`` for 0.995."""
    return f"coverage{100 * level:g}"


def statistic_names(levels: Sequence[float] = COVERAGE_LEVELS) -> list[str]:
    """The columns of :func:`run_sums` (and of what :func:`metrics_from_sums` reads), in order."""
    return ["n", "sse", "sae", "sum_y", "sum_y2", "sum_nll", *map(coverage_name, levels)]


def run_index(run_id) -> tuple[np.ndarray, np.ndarray]:
    """Sorted unique run ids and, per row, the position of its run among them."""
    runs, index = np.unique(np.asarray(run_id).astype(str), return_inverse=True)
    return runs, index.ravel()


def run_sums(
    y, mean, std, run_index_: np.ndarray, n_runs: int, levels: Sequence[float] = COVERAGE_LEVELS
) -> np.ndarray:
    """Per-run sufficient statistics of one model's predictions, shape ``(n_runs, S)``.

    Columns: rows, sum of squared errors, sum of absolute errors, sum of
    ``y``, sum of ``y**2``, sum of the Gaussian negative log predictive
    density, and per level in ``levels`` the number of rows inside the
    central predictive interval ``mean +- z std``. NaN predictions (a failed
    fit) give NaN sums.
    """
    y, mean, std = (np.asarray(a, dtype=float).ravel() for a in (y, mean, std))
    if not (len(y) == len(mean) == len(std) == len(run_index_)):
        raise ValueError(
            f"intervals: y, mean, std and run_id differ in length "
            f"({len(y)}, {len(mean)}, {len(std)}, {len(run_index_)})"
        )
    if len(y) == 0:
        raise ValueError("intervals: no rows to score")
    if np.any(std <= 0):
        raise ValueError("intervals: every predictive std must be positive")
    error = y - mean
    columns = [
        np.ones_like(y),
        error**2,
        np.abs(error),
        y,
        y**2,
        -log_predictive_density(y, mean, std),
    ]
    for level in levels:
        z = NormalDist().inv_cdf(0.5 + level / 2.0)
        inside = (np.abs(error) <= z * std).astype(float)
        columns.append(np.where(np.isnan(error + std), np.nan, inside))
    rows = np.column_stack(columns)
    sums = np.zeros((n_runs, rows.shape[1]))
    np.add.at(sums, run_index_, rows)
    return sums


def metrics_from_sums(sums: np.ndarray, levels: Sequence[float] = COVERAGE_LEVELS) -> dict:
    """Every metric from (weighted) totals of :func:`run_sums`, over the last axis.

    ``sums`` has shape ``(..., S)``; each metric comes back with shape ``(...)``.
    """
    n, sse, sae, sum_y, sum_y2, sum_nll = (sums[..., i] for i in range(6))
    with np.errstate(invalid="ignore", divide="ignore"):
        total = sum_y2 - sum_y**2 / n
        out = {
            "rmse": np.sqrt(sse / n),
            "mae": sae / n,
            # a constant target has no R^2 (as wheelgp.evaluate.metrics.r2)
            "r2": np.where(total > 0, 1.0 - sse / np.where(total > 0, total, 1.0), np.nan),
            "nlpd": sum_nll / n,
        }
        for i, level in enumerate(levels):
            out[coverage_name(level)] = sums[..., 6 + i] / n
    return out


def resampled_metrics(
    weights: np.ndarray, sums: np.ndarray, levels: Sequence[float] = COVERAGE_LEVELS
) -> dict:
    """Every metric in every resample: ``metrics_from_sums(weights @ sums)``.

    ``weights`` is ``(B, runs)`` (:func:`bootstrap_weights`); ``sums`` is
    ``(runs, S)`` (:func:`run_sums`) or a stack ``(..., runs, S)`` of several
    score columns on the same runs (one block per seed, say), all resampled on
    the same weights. Each metric comes back with shape ``(..., B)``.
    """
    return metrics_from_sums(weights @ sums, levels)


class RunBootstrap:
    """By-run bootstrap of several models' predictions of the same test rows.

    Parameters
    ----------
    y : array of shape (n,)
        observed test targets.
    run_id : array of shape (n,)
        the run each row belongs to (whole runs are resampled).
    n_resamples : int
    seed : int
        seeds the run weights; every model shares them (paired resampling).
    level : float
        two-sided probability of the percentile intervals.
    coverage_levels : sequence of float
        nominal probabilities of the predictive intervals whose empirical
        coverage is a metric (``coverage95`` etc.).

    Use :meth:`add` per model, then :meth:`intervals` and :meth:`difference`.
    """

    def __init__(
        self,
        y,
        run_id,
        n_resamples: int = N_RESAMPLES,
        seed: int = 0,
        level: float = INTERVAL_LEVEL,
        coverage_levels: Sequence[float] = COVERAGE_LEVELS,
    ):
        if not 0.0 < level < 1.0:
            raise ValueError(f"intervals: level must be in (0, 1), got {level}")
        self.y = np.asarray(y, dtype=float).ravel()
        self.runs, self._index = run_index(run_id)
        if len(self._index) != len(self.y):
            raise ValueError(
                f"intervals: y has {len(self.y)} rows but run_id has {len(self._index)}"
            )
        self.level = level
        self.n_resamples = n_resamples
        self.seed = seed
        self.coverage_levels = tuple(coverage_levels)
        self.metrics = (*POINT_METRICS, *map(coverage_name, self.coverage_levels))
        self.weights = bootstrap_weights(len(self.runs), n_resamples, seed)
        self.run_sums: dict[str, np.ndarray] = {}
        self.points: dict[str, dict[str, float]] = {}
        self.samples: dict[str, dict[str, np.ndarray]] = {}

    @property
    def n_runs(self) -> int:
        return len(self.runs)

    def add(self, name: str, mean, std) -> RunBootstrap:
        """Add one model's predictive mean and std of the rows (in ``y``'s order)."""
        sums = run_sums(self.y, mean, std, self._index, self.n_runs, self.coverage_levels)
        self.run_sums[name] = sums
        point = metrics_from_sums(sums.sum(axis=0), self.coverage_levels)
        self.points[name] = {k: float(v) for k, v in point.items()}
        self.samples[name] = resampled_metrics(self.weights, sums, self.coverage_levels)
        return self

    def _bounds(self, samples: np.ndarray) -> tuple[float, float]:
        return percentile_interval(samples, self.n_runs, self.level)

    def intervals(self, name: str) -> pd.DataFrame:
        """``metric, value, low, high`` of one model (``value``: on all test rows)."""
        rows = []
        for metric in self.metrics:
            low, high = self._bounds(self.samples[name][metric])
            rows.append(dict(metric=metric, value=self.points[name][metric], low=low, high=high))
        return pd.DataFrame(rows)

    def difference(self, name: str, reference: str) -> pd.DataFrame:
        """``metric, value, low, high`` of ``name`` minus ``reference``, resampled on the same runs.

        ``beats`` is True where the metric is lower-is-better and the whole
        interval lies below zero (for R^2 and coverage it is always False:
        higher R^2 is better, and coverage is judged against its nominal
        level, not against another model).
        """
        rows = []
        for metric in self.metrics:
            samples = self.samples[name][metric] - self.samples[reference][metric]
            low, high = self._bounds(samples)
            value = self.points[name][metric] - self.points[reference][metric]
            rows.append(
                dict(
                    metric=metric,
                    value=value,
                    low=low,
                    high=high,
                    beats=bool(metric in LOWER_IS_BETTER and high < 0),
                )
            )
        return pd.DataFrame(rows)

    def per_run(self, name: str) -> pd.DataFrame:
        """Each test run's own metrics for one model: ``run_id, n, rmse, mae, nlpd, coverage..``."""
        metrics = metrics_from_sums(self.run_sums[name], self.coverage_levels)
        frame = pd.DataFrame({"run_id": self.runs, "n": self.run_sums[name][:, 0].astype(int)})
        for metric in self.metrics:
            if metric != "r2":  # a run's own R^2 measures its within-run spread, not the model
                frame[metric] = metrics[metric]
        return frame


def metric_intervals(
    y, mean, std, run_id, n_resamples: int = N_RESAMPLES, seed: int = 0, level=INTERVAL_LEVEL
) -> pd.DataFrame:
    """One model's test metrics with by-run bootstrap intervals: ``metric, value, low, high``."""
    return (
        RunBootstrap(y, run_id, n_resamples, seed, level).add("model", mean, std).intervals("model")
    )


def difference_intervals(
    y,
    prediction: tuple,
    reference: tuple,
    run_id,
    n_resamples: int = N_RESAMPLES,
    seed: int = 0,
    level=INTERVAL_LEVEL,
) -> pd.DataFrame:
    """Paired differences ``prediction - reference`` of every metric, same runs resampled.

    ``prediction`` and ``reference`` are ``(mean, std)`` pairs of arrays of
    the rows of ``y``. Returns ``metric, value, low, high, beats``.
    """
    boot = RunBootstrap(y, run_id, n_resamples, seed, level)
    boot.add("a", *prediction).add("b", *reference)
    return boot.difference("a", "b")


def bootstrap_from_predictions(
    predictions: pd.DataFrame,
    n_resamples: int = N_RESAMPLES,
    seed: int = 0,
    level: float = INTERVAL_LEVEL,
) -> RunBootstrap:
    """A :class:`RunBootstrap` of a long prediction table (one block of rows per model).

    ``predictions`` has columns ``model, run_id, step, y, mean, std``; every
    model must predict the same ``(run_id, step)`` rows with the same ``y``.
    """
    needed = ["model", "run_id", "step", "y", "mean", "std"]
    missing = [c for c in needed if c not in predictions.columns]
    if missing:
        raise ValueError(f"intervals: predictions have no column(s) {missing}")
    models = list(dict.fromkeys(predictions["model"]))
    if not models:
        raise ValueError("intervals: no predictions")
    blocks = {
        m: predictions[predictions["model"] == m].sort_values(["run_id", "step"], kind="stable")
        for m in models
    }
    first = blocks[models[0]]
    boot = RunBootstrap(first["y"], first["run_id"], n_resamples, seed, level)
    keys = first[["run_id", "step"]].to_numpy()
    for model, block in blocks.items():
        if len(block) != len(first) or not (block[["run_id", "step"]].to_numpy() == keys).all():
            raise ValueError(
                f"intervals: model {model!r} predicts other test rows than {models[0]!r}"
            )
        if not np.array_equal(block["y"].to_numpy(), first["y"].to_numpy()):
            raise ValueError(
                f"intervals: model {model!r} has other test targets than {models[0]!r}"
            )
        boot.add(model, block["mean"], block["std"])
    return boot


def format_interval(value: float, low: float, high: float, fmt: str = ".3g") -> str:
    """``4.76 [4.39, 5.12]``; ``4.76 [n/a]`` without an interval."""
    if value is None or not np.isfinite(value):
        return "n/a"
    if not (np.isfinite(low) and np.isfinite(high)):
        return f"{value:{fmt}} [n/a]"
    return f"{value:{fmt}} [{low:{fmt}}, {high:{fmt}}]"


def interval_cells(
    frame: pd.DataFrame, column: str, fmt: str = ".3g", missing: str | None = None
) -> list[str]:
    """``frame[column]`` with its ``_low``/``_high`` columns as :func:`format_interval` cells.

    ``missing``: the cell of a row without a value (default ``format_interval``'s
    ``n/a``), e.g. ``""`` where a difference does not apply to the row.
    """
    return [
        missing if missing is not None and pd.isna(v) else format_interval(v, lo, hi, fmt)
        for v, lo, hi in zip(
            frame[column], frame[f"{column}_low"], frame[f"{column}_high"], strict=True
        )
    ]


def intervals_frame(boot: RunBootstrap, names: Sequence[str] | None = None) -> pd.DataFrame:
    """Tidy ``model, metric, value, low, high`` of several models of one bootstrap."""
    frames = [boot.intervals(n).assign(model=n) for n in (names or list(boot.points))]
    frame = pd.concat(frames, ignore_index=True)
    return frame[["model", "metric", "value", "low", "high"]]


def predictions_frame(
    model: str, test: pd.DataFrame, target: str, mean, std, extra: Mapping | None = None
) -> pd.DataFrame:
    """One model's test predictions in the long layout :func:`bootstrap_from_predictions` reads."""
    frame = pd.DataFrame(
        {
            "model": model,
            "run_id": test["run_id"].astype(str).to_numpy(),
            "step": test["step"].to_numpy() if "step" in test else np.arange(len(test)),
            "y": test[target].to_numpy(dtype=float),
            "mean": np.asarray(mean, dtype=float),
            "std": np.asarray(std, dtype=float),
        }
    )
    for key, value in reversed(list((extra or {}).items())):
        frame.insert(0, key, value)
    return frame


def stratum_weights(boot: RunBootstrap, stratum: int) -> np.ndarray:
    """The run weights of one stratum of a pooled bootstrap (:func:`pooled_difference`).

    Stratum 0 reuses ``boot``'s own weights, so a pooled result over one stratum
    is that bootstrap's; stratum ``k`` draws its own with seed ``boot.seed + k``,
    so the strata are resampled independently of each other.
    """
    if stratum == 0:
        return boot.weights
    return bootstrap_weights(boot.n_runs, boot.n_resamples, boot.seed + stratum)


def pooled_difference(
    boots: Sequence[RunBootstrap], name: str, reference: str, level: float | None = None
) -> pd.DataFrame:
    """Mean over strata (split repeats) of the paired difference ``name - reference``.

    Each element of ``boots`` is the by-run bootstrap of one split repeat's test
    (or validation) runs, holding both models. The statistic is the mean over
    the strata of each stratum's paired difference; its interval comes from a
    stratified bootstrap: in each resample every stratum's runs are resampled
    within that stratum (:func:`stratum_weights`), the difference is taken on
    the same run weights for both models, and the strata's differences are
    averaged. So every split weighs the same however many test runs it has,
    and the spread within each split is what the interval measures (the
    choice of split is fixed, as in a stratified design).

    Returns ``metric, value, low, high, beats, worse, strata``: ``beats``
    (``worse``) where the metric is lower-is-better and the interval lies below
    (above) zero. With one stratum every number equals
    ``boots[0].difference(name, reference)``. NaN intervals where any stratum
    has fewer than :data:`MIN_RUNS` runs or a NaN resample.
    """
    boots = list(boots)
    if not boots:
        raise ValueError("intervals: no strata to pool")
    sizes = {b.n_resamples for b in boots}
    if len(sizes) != 1:
        raise ValueError(f"intervals: strata have different numbers of resamples {sorted(sizes)}")
    levels = {b.coverage_levels for b in boots}
    if len(levels) != 1:
        raise ValueError("intervals: strata measure coverage at different levels")
    level = boots[0].level if level is None else level
    coverage_levels = boots[0].coverage_levels
    points, samples = [], []
    for k, boot in enumerate(boots):
        for model in (name, reference):
            if model not in boot.run_sums:
                raise ValueError(f"intervals: stratum {k} has no model {model!r}")
        weights = stratum_weights(boot, k)
        a = resampled_metrics(weights, boot.run_sums[name], coverage_levels)
        b = resampled_metrics(weights, boot.run_sums[reference], coverage_levels)
        samples.append({m: a[m] - b[m] for m in boot.metrics})
        points.append({m: boot.points[name][m] - boot.points[reference][m] for m in boot.metrics})
    fewest = min(b.n_runs for b in boots)
    rows = []
    for metric in boots[0].metrics:
        pooled = np.mean([s[metric] for s in samples], axis=0)
        low, high = percentile_interval(pooled, fewest, level)
        value = float(np.mean([p[metric] for p in points]))
        lower_better = metric in LOWER_IS_BETTER
        rows.append(
            dict(
                metric=metric,
                value=value,
                low=low,
                high=high,
                beats=bool(lower_better and high < 0),
                worse=bool(lower_better and low > 0),
                strata=len(boots),
            )
        )
    return pd.DataFrame(rows)
