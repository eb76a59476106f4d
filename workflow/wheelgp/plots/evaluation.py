"""Figures of the evaluation stage: learning curves (Figs 3.12/3.13) and the comparison."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from matplotlib.ticker import NullLocator

from wheelgp.plots.common import plt

#: y-axis labels of the learning-curve scores.
SCORE_LABELS = {
    "fraction_of_full": "test $R^2$ / final model's test $R^2$",
    "r2": "test $R^2$",
}


def learning_curve_figure(curves: pd.DataFrame, title: str, score: str = "fraction_of_full"):
    """One panel per method: test score against training size, mean and min-max band.

    Parameters
    ----------
    curves : DataFrame
        the concatenated ``learning_curve`` tables of one dataset with a
        ``method`` column (``method, size, seed, r2, fraction_of_full``).
    title : str
    score : ``"fraction_of_full"`` (what the thesis plots) or ``"r2"``.

    The x axis is logarithmic (sizes grow geometrically); the band spans the
    seeds' minimum to maximum, the line is their mean. Points of sparse GPs
    (a ``model_kind`` column equal to ``"sparse"``: every training row, one seed)
    continue the exact curve as a dashed line with square markers, labelled
    with their number of inducing points.
    """
    if score not in SCORE_LABELS:
        raise ValueError(f"learning curve figure: score must be one of {list(SCORE_LABELS)}")
    methods = sorted(curves["method"].unique()) if len(curves) else []
    n = max(len(methods), 1)
    ncols = min(3, n)
    nrows = math.ceil(n / ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(4.2 * ncols, 3.4 * nrows), squeeze=False, sharey=True
    )
    for ax, method in zip(axes.flat, methods, strict=False):
        data = curves[curves["method"] == method]
        sparse = (
            data["model_kind"] == "sparse" if "model_kind" in data else np.zeros(len(data), bool)
        )
        exact, data_sparse = data[~sparse], data[sparse]
        stats = exact.groupby("size")[score].agg(["mean", "min", "max"]).sort_index()
        sizes = stats.index.to_numpy(dtype=float)
        ax.fill_between(sizes, stats["min"], stats["max"], alpha=0.25, label="min-max over seeds")
        ax.plot(sizes, stats["mean"], marker="o", label="exact GP, mean over seeds")
        ticks = list(sizes)
        if len(data_sparse):
            points = data_sparse.groupby("size")[score].mean().sort_index()
            xs = np.concatenate([sizes[-1:], points.index.to_numpy(dtype=float)])
            ys = np.concatenate([stats["mean"].to_numpy()[-1:], points.to_numpy()])
            m = data_sparse["inducing"].dropna().astype(int).unique()
            label = "sparse GP" + (
                f", m = {', '.join(str(v) for v in sorted(m))}" if len(m) else ""
            )
            ax.plot(
                xs[-len(points) - 1 :],
                ys[-len(points) - 1 :],
                ls="--",
                marker="s",
                color="tab:red",
                label=label,
            )
            ticks += list(points.index.to_numpy(dtype=float))
        ax.set_xscale("log")
        ax.set_xticks(ticks, [f"{int(v)}" for v in ticks])
        ax.xaxis.set_minor_locator(NullLocator())
        ax.set_title(method)
        ax.set_xlabel("training-set size")
        if score == "fraction_of_full":
            ax.axhline(1.0, color="grey", lw=0.8, ls=":")
    for ax in axes.flat[len(methods) :]:
        ax.set_visible(False)
    for ax in axes[:, 0]:
        ax.set_ylabel(SCORE_LABELS[score])
    if methods:
        axes.flat[0].legend(loc="lower right", fontsize="small")
    fig.suptitle(title)
    return fig


KIND_COLOURS = {"basic": "tab:grey", "final": "tab:blue", "peer": "tab:orange"}


def _error_bars(data: pd.DataFrame, metric: str) -> np.ndarray | None:
    """``(2, n)`` distances from each value down to its interval's low end and up to its high."""
    if f"{metric}_low" not in data or f"{metric}_high" not in data:
        return None
    if data[[f"{metric}_low", f"{metric}_high"]].isna().all().all():
        return None  # no interval (a single test run): draw none rather than a false zero
    values = data[metric].to_numpy(dtype=float)
    low = np.nan_to_num(values - data[f"{metric}_low"].to_numpy(dtype=float))
    high = np.nan_to_num(data[f"{metric}_high"].to_numpy(dtype=float) - values)
    return np.vstack([low, high])


def comparison_figure(overall: pd.DataFrame, dataset: str, title: str | None = None):
    """Test RMSE and NLPD of the basic model, every method's final model and every peer.

    Parameters
    ----------
    overall : DataFrame from :func:`wheelgp.tables.evaluation.overall_table`.
    dataset : the dataset whose rows are drawn.

    Bars are coloured by kind (basic, final, peer) and carry their by-run
    bootstrap interval as an error bar (when the table has ``_low``/``_high``
    columns); the basic model's, the plain SE-ARD GP's and the best peer's
    values are drawn as reference lines, and the final models that meet the
    goal (every paired difference's interval below zero, coverage interval
    overlapping [0.92, 0.98]) are marked with a star.
    """
    data = overall[overall["dataset"] == dataset].reset_index(drop=True)
    if data.empty:
        raise ValueError(f"comparison figure: no rows for dataset {dataset!r}")
    fig, axes = plt.subplots(1, 2, figsize=(max(7.0, 0.55 * len(data) * 2 + 3), 3.8))
    x = np.arange(len(data))
    references = [("basic", "--"), ("se_ard", "-.")]
    if "best_peer" in data and data["best_peer"].iloc[0]:
        references.append((data["best_peer"].iloc[0], ":"))
    for ax, metric, label in ((axes[0], "rmse", "test RMSE"), (axes[1], "nlpd", "test NLPD")):
        ax.bar(
            x,
            data[metric],
            yerr=_error_bars(data, metric),
            capsize=3,
            color=[KIND_COLOURS.get(k, "tab:green") for k in data["kind"]],
        )
        for entry, style in dict(references).items():
            ref = data.loc[data["entry"] == entry, metric]
            if len(ref):
                ax.axhline(float(ref.iloc[0]), color="black", lw=0.8, ls=style, label=entry)
        for i in np.flatnonzero(data["meets_goal"].to_numpy(dtype=bool)):
            ax.annotate("*", (x[i], data[metric].iloc[i]), ha="center", va="bottom")
        ax.set_xticks(x, data["entry"], rotation=45, ha="right")
        ax.set_ylabel(label)
        ax.legend(fontsize="small")
    if _error_bars(data, "rmse") is None:
        fig.text(0.5, 0.01, "no intervals (fewer than two test runs)", ha="center")
    fig.suptitle(title or f"{dataset}: final models and peers on the test set")
    return fig


def calibration_figure(calibration: pd.DataFrame, dataset: str, title: str | None = None):
    """Empirical against nominal coverage of the central predictive intervals.

    Parameters
    ----------
    calibration : DataFrame from :func:`wheelgp.tables.evaluation.calibration_table`
        (``dataset, entry, kind, nominal, coverage, low, high``).
    dataset : the dataset whose rows are drawn.

    Left panel: the final GP models (and the basic GP); right panel: the
    peers. Each line is one model, with its by-run bootstrap interval at
    every level; the diagonal is perfect calibration (below it: intervals
    too narrow, over-confident).
    """
    data = calibration[calibration["dataset"] == dataset]
    if data.empty:
        raise ValueError(f"calibration figure: no rows for dataset {dataset!r}")
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.4), sharey=True)
    panels = ((axes[0], ("basic", "final"), "GP models"), (axes[1], ("peer",), "peers"))
    for ax, kinds, name in panels:
        ax.plot([0, 1], [0, 1], color="grey", lw=0.8, ls=":", label="nominal")
        for entry, rows in data[data["kind"].isin(kinds)].groupby("entry", sort=True):
            rows = rows.sort_values("nominal")
            nominal = rows["nominal"].to_numpy(dtype=float)
            coverage = rows["coverage"].to_numpy(dtype=float)
            err = None
            if rows[["low", "high"]].notna().any().any():
                err = np.vstack(
                    [
                        np.nan_to_num(coverage - rows["low"].to_numpy(dtype=float)),
                        np.nan_to_num(rows["high"].to_numpy(dtype=float) - coverage),
                    ]
                )
            ax.errorbar(nominal, coverage, yerr=err, marker="o", ms=3, capsize=2, label=entry)
        ax.set_xlim(0.4, 1.02)
        ax.set_ylim(0.0, 1.02)
        ax.set_xlabel("nominal coverage of the central interval")
        ax.set_title(name)
        ax.legend(fontsize="x-small", loc="upper left")
    axes[0].set_ylabel("empirical coverage on the test runs")
    fig.suptitle(title or f"{dataset}: calibration of the predictive intervals")
    return fig


def force_over_time_figure(
    predictions: pd.DataFrame, runs: list[str], models: dict[str, str], title: str, dt: float
):
    """Predicted and simulated force_x over time for a few test runs.

    Parameters
    ----------
    predictions : DataFrame ``model, run_id, step, y, mean, std`` (one input set).
    runs : the run ids drawn, one panel each.
    models : ``{model name in predictions: legend label}``.
    title : figure title.
    dt : seconds between two rows.

    Each model's mean is a line and its central 95 % predictive interval
    (mean +- 1.96 std) a band; the simulated force is black.
    """
    colours = ["tab:blue", "tab:orange", "tab:green"]
    fig, axes = plt.subplots(len(runs), 1, figsize=(8.0, 2.2 * len(runs)), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, run in zip(axes, runs, strict=True):
        first = True
        for colour, (model, label) in zip(colours, models.items(), strict=False):
            part = predictions[(predictions["model"] == model) & (predictions["run_id"] == run)]
            part = part.sort_values("step")
            t = part["step"].to_numpy() * dt
            mean, std = part["mean"].to_numpy(), part["std"].to_numpy()
            ax.fill_between(t, mean - 1.96 * std, mean + 1.96 * std, color=colour, alpha=0.2)
            ax.plot(t, mean, color=colour, lw=1.2, label=f"{label} (mean, 95 % band)")
            if first:
                ax.plot(t, part["y"].to_numpy(), color="black", lw=1.0, label="simulated")
                first = False
        ax.set_ylabel("force_x [N]")
        ax.set_title(f"test run {run}", fontsize="small")
    axes[0].legend(fontsize="x-small", loc="best")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title)
    return fig
