"""Result tables of the evaluation stage (thesis Tables 3.3-3.8, the overall comparison per
split repeat, and its summary over repeats)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

#: Display names of the thesis's three models (Tables 3.3-3.8).
MODEL_LABELS = {"basic": "Basic model", "found": "Found model", "final": "Final model"}
#: Interval of the 95 % coverage that counts as calibrated.
COVERAGE_TARGET = (0.92, 0.98)
#: The peer every method is compared with in the overall table.
REFERENCE_PEER = "hgb"
#: Test metrics of the overall table that the summary over split repeats aggregates.
SUMMARY_METRICS = ("rmse", "mae", "r2", "nlpd", "coverage95")


def _by_model(frame: pd.DataFrame, what: str) -> pd.DataFrame:
    missing = sorted(set(MODEL_LABELS) - set(frame["model"]))
    if missing:
        raise ValueError(f"method table: {what} have no row for model(s) {missing}")
    return frame.set_index("model").loc[list(MODEL_LABELS)].reset_index()


def method_table(results: pd.DataFrame) -> pd.DataFrame:
    """One method on one dataset as the thesis prints it (Tables 3.3-3.8), times aside.

    Parameters
    ----------
    results : DataFrame from ``evaluate_method`` (``model, rmse, mae, ...``).

    Returns
    -------
    DataFrame with rows Basic/Found/Final model and columns ``Model, RMSE,
    MAE``: reruns give equal contents. The thesis's training-time column is
    :func:`method_timings`, a table of its own.
    """
    frame = _by_model(results[["model", "rmse", "mae"]], "results")
    return pd.DataFrame(
        {
            "Model": frame["model"].map(MODEL_LABELS),
            "RMSE": frame["rmse"].to_numpy(dtype=float),
            "MAE": frame["mae"].to_numpy(dtype=float),
        }
    )


def method_timings(timings: pd.DataFrame) -> pd.DataFrame:
    """The training times of the three models (the time column of Tables 3.3-3.8).

    ``Model, Training time [s]``; the final model's time includes its tuning (as
    the thesis's final times include theirs). Wall-clock: differs between reruns.
    """
    frame = _by_model(timings[["model", "train_seconds"]], "timings")
    return pd.DataFrame(
        {
            "Model": frame["model"].map(MODEL_LABELS),
            "Training time [s]": frame["train_seconds"].to_numpy(dtype=float),
        }
    )


def overall_table(gp_results: pd.DataFrame, peer_results: pd.DataFrame) -> pd.DataFrame:
    """Every method's final model, the basic model and the peers, per dataset.

    Parameters
    ----------
    gp_results : DataFrame
        the concatenated ``evaluate_method`` results with columns ``dataset``
        and ``method`` added.
    peer_results : DataFrame
        the concatenated ``evaluate_peers`` results with ``dataset`` added.

    Returns
    -------
    DataFrame, one row per (dataset, entry): ``dataset, entry, kind`` (``basic``,
    ``final``, ``peer``), ``n_train, rmse, mae, r2, nlpd, coverage95``, the
    differences ``rmse_vs_basic, nlpd_vs_basic, rmse_vs_hgb, nlpd_vs_hgb``
    (negative: better than the reference), ``coverage_ok`` (coverage in
    [0.92, 0.98]) and ``meets_goal``: lower RMSE *and* NLPD than both the basic
    model and the gradient-boosted trees, with ``coverage_ok``.

    The basic model is the same fit for every method of a dataset (same
    rows, seed and kernel), so it appears once, taken from the first method
    in name order.
    """
    metrics = ["n_train", "rmse", "mae", "r2", "nlpd", "coverage95"]
    for name, frame, needed in (
        ("gp results", gp_results, ["dataset", "method", "model", *metrics]),
        ("peer results", peer_results, ["dataset", "model", *metrics]),
    ):
        missing = [c for c in needed if c not in frame.columns]
        if missing:
            raise ValueError(f"overall table: {name} have no column(s) {missing}")
    blocks = []
    for dataset in sorted(set(gp_results["dataset"]) | set(peer_results["dataset"])):
        gp = gp_results[gp_results["dataset"] == dataset].sort_values("method", kind="stable")
        peers = peer_results[peer_results["dataset"] == dataset]
        basic = gp[gp["model"] == "basic"].head(1).assign(entry="basic", kind="basic")
        final = gp[gp["model"] == "final"].assign(entry=lambda f: f["method"], kind="final")
        peer = peers.assign(entry=peers["model"], kind="peer")
        block = pd.concat([basic, final, peer], ignore_index=True)[
            ["entry", "kind", *metrics]
        ].copy()
        block.insert(0, "dataset", dataset)
        for reference, rows in (("basic", basic), ("hgb", peers[peers["model"] == REFERENCE_PEER])):
            for metric in ("rmse", "nlpd"):
                value = float(rows[metric].iloc[0]) if len(rows) else np.nan
                block[f"{metric}_vs_{reference}"] = block[metric] - value
        low, high = COVERAGE_TARGET
        block["coverage_ok"] = block["coverage95"].between(low, high)
        beats = np.ones(len(block), dtype=bool)
        for column in ("rmse_vs_basic", "nlpd_vs_basic", "rmse_vs_hgb", "nlpd_vs_hgb"):
            # a missing reference (NaN) can't be beaten: the goal stays unmet
            beats &= (block[column] < 0).to_numpy()
        block["meets_goal"] = beats & block["coverage_ok"].to_numpy()
        blocks.append(block)
    if not blocks:
        raise ValueError("overall table: no results given")
    table = pd.concat(blocks, ignore_index=True)
    table["n_train"] = table["n_train"].astype("int64")
    return table


def repeats_summary(
    tables: Mapping[int, pd.DataFrame], metrics: Sequence[str] = SUMMARY_METRICS
) -> pd.DataFrame:
    """Mean and spread over split repeats of every row of the per-repeat overall tables.

    Parameters
    ----------
    tables : mapping ``repeat -> DataFrame`` from :func:`overall_table`, one per split repeat.
    metrics : the columns to aggregate.

    Returns
    -------
    DataFrame, one row per (dataset, entry) in the order of their first appearance
    (repeats in ascending order): ``dataset, entry, kind, repeats`` (how many repeats
    have the row), then ``<metric>_mean`` and ``<metric>_std`` per metric (the sample
    standard deviation over repeats, ddof=1: NaN with a single repeat), and
    ``meets_goal_repeats``, in how many repeats the row met the goal.
    """
    if not tables:
        raise ValueError("repeats summary: no per-repeat tables given")
    frames = []
    for repeat in sorted(tables):
        frame = tables[repeat]
        missing = [
            c for c in ("dataset", "entry", "kind", "meets_goal", *metrics) if c not in frame
        ]
        if missing:
            raise ValueError(f"repeats summary: repeat {repeat}'s table has no column(s) {missing}")
        frames.append(frame.assign(repeat=repeat))
    every = pd.concat(frames, ignore_index=True)
    keys = ["dataset", "entry", "kind"]
    grouped = every.groupby(keys, sort=False)
    summary = grouped["repeat"].nunique().rename("repeats").reset_index()
    for metric in metrics:
        values = grouped[metric]
        summary[f"{metric}_mean"] = values.mean().to_numpy(dtype=float)
        summary[f"{metric}_std"] = values.std(ddof=1).to_numpy(dtype=float)
    summary["meets_goal_repeats"] = grouped["meets_goal"].sum().to_numpy().astype("int64")
    summary["repeats"] = summary["repeats"].astype("int64")
    return summary
