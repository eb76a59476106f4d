"""By-run bootstrap intervals of the multi-fidelity curve.

Rows of one run are one trajectory, so the test set is resampled by run: a
resample draws test runs with replacement and every model, seed and subset
size is scored on the same draw, which makes the differences paired. A
point's score is the mean over seeds (the seeds draw different subsets of
high-fidelity training runs) of the per-seed test RMSE / NLPD; the interval
is the percentile interval of that mean over resamples. The interval
therefore covers the test-run sampling; the spread over subset draws is
reported beside it (``rmse_seed_sd``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: Columns of the per-run table the curve is scored from.
PER_RUN_COLUMNS = (
    "model",
    "n_high_runs",
    "seed",
    "run_id",
    "status",
    "n_rows",
    "sse",
    "nlpd_sum",
    "inside95",
)


def run_weights(n_runs: int, n_bootstrap: int, seed: int) -> np.ndarray:
    """``(n_bootstrap, n_runs)`` counts of each test run in each resample."""
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, n_runs, size=(n_bootstrap, n_runs))
    weights = np.zeros((n_bootstrap, n_runs))
    np.add.at(weights, (np.arange(n_bootstrap)[:, None], draws), 1.0)
    return weights


def _matrices(per_run: pd.DataFrame, runs: list, seeds: list):
    """``sse, nlpd, inside`` as (seeds, runs) arrays and ``rows`` per run."""
    table = per_run.set_index(["seed", "run_id"])
    index = pd.MultiIndex.from_product([seeds, runs], names=["seed", "run_id"])
    table = table.reindex(index)
    shape = (len(seeds), len(runs))
    sse = table["sse"].to_numpy(float).reshape(shape)
    nlpd = table["nlpd_sum"].to_numpy(float).reshape(shape)
    inside = table["inside95"].to_numpy(float).reshape(shape)
    rows = table["n_rows"].to_numpy(float).reshape(shape)[0]
    return sse, nlpd, inside, rows


def _scores(sse, nlpd, rows, weights):
    """Mean-over-seeds RMSE and NLPD for every weight vector (rows of ``weights``)."""
    n = weights @ rows  # (B,)
    rmse = np.sqrt((weights @ sse.T) / n[:, None]).mean(axis=1)
    mean_nlpd = ((weights @ nlpd.T) / n[:, None]).mean(axis=1)
    return rmse, mean_nlpd


def _interval(values: np.ndarray, level: float) -> tuple[float, float]:
    tail = 50.0 * (1.0 - level)
    low, high = np.nanpercentile(values, [tail, 100.0 - tail])
    return float(low), float(high)


def curve_table(
    per_run: pd.DataFrame,
    reference: str,
    n_bootstrap: int = 2000,
    seed: int = 0,
    level: float = 0.95,
) -> pd.DataFrame:
    """Score per (model, n_high_runs) with by-run bootstrap intervals.

    Parameters
    ----------
    per_run : DataFrame with :data:`PER_RUN_COLUMNS`
        one row per (model, n_high_runs, seed, test run); a failed fit has
        NaN sums and makes its point NaN.
    reference : str
        the model the differences and ratios are taken against (the
        single-fidelity GP), at the same subset size and seeds.

    Returns
    -------
    DataFrame sorted by model and size: ``rmse``, ``nlpd``, ``coverage95``
    (point values), their intervals (``*_low``, ``*_high``), ``rmse_ratio``
    and ``rmse_diff`` / ``nlpd_diff`` against ``reference`` with intervals,
    ``beats_reference`` (the RMSE difference interval is below zero) and
    ``rmse_seed_sd`` (spread of the per-seed RMSE over subset draws). With a
    single test run there is no interval (NaN) and no model beats another.
    """
    runs = sorted(per_run["run_id"].unique())
    seeds = sorted(per_run["seed"].unique())
    weights = run_weights(len(runs), n_bootstrap, seed)
    full = np.ones((1, len(runs)))
    scores = {}
    for (model, size), group in per_run.groupby(["model", "n_high_runs"], sort=True):
        sse, nlpd, inside, rows = _matrices(group, runs, seeds)
        point_rmse, point_nlpd = _scores(sse, nlpd, rows, full)
        boot_rmse, boot_nlpd = _scores(sse, nlpd, rows, weights)
        per_seed_rmse = np.sqrt(sse.sum(axis=1) / rows.sum())
        scores[model, int(size)] = {
            "rmse": float(point_rmse[0]),
            "nlpd": float(point_nlpd[0]),
            "coverage95": float(np.mean(inside.sum(axis=1) / rows.sum())),
            "boot_rmse": boot_rmse,
            "boot_nlpd": boot_nlpd,
            "rmse_seed_sd": float(np.std(per_seed_rmse)) if len(seeds) > 1 else 0.0,
            "status": ",".join(sorted(set(group["status"]))),
        }
    out = []
    for (model, size), s in sorted(scores.items()):
        ref = scores.get((reference, size))
        row = {
            "model": model,
            "n_high_runs": size,
            "n_seeds": len(seeds),
            "n_test_runs": len(runs),
            "status": s["status"],
            "rmse": s["rmse"],
        }
        row["rmse_low"], row["rmse_high"] = _interval(s["boot_rmse"], level)
        row["nlpd"] = s["nlpd"]
        row["nlpd_low"], row["nlpd_high"] = _interval(s["boot_nlpd"], level)
        row["coverage95"] = s["coverage95"]
        row["rmse_seed_sd"] = s["rmse_seed_sd"]
        if ref is None:
            for key in ("rmse_ratio", "rmse_diff", "nlpd_diff"):
                row[key] = row[f"{key}_low"] = row[f"{key}_high"] = float("nan")
        else:
            row["rmse_ratio"] = s["rmse"] / ref["rmse"]
            row["rmse_ratio_low"], row["rmse_ratio_high"] = _interval(
                s["boot_rmse"] / ref["boot_rmse"], level
            )
            row["rmse_diff"] = s["rmse"] - ref["rmse"]
            row["rmse_diff_low"], row["rmse_diff_high"] = _interval(
                s["boot_rmse"] - ref["boot_rmse"], level
            )
            row["nlpd_diff"] = s["nlpd"] - ref["nlpd"]
            row["nlpd_diff_low"], row["nlpd_diff_high"] = _interval(
                s["boot_nlpd"] - ref["boot_nlpd"], level
            )
        if len(runs) < 2:
            # one test run: every resample is that run, a zero-width interval that
            # would claim certainty it does not have
            for key in [k for k in row if k.endswith(("_low", "_high"))]:
                row[key] = float("nan")
        row["beats_reference"] = bool(model != reference and row["rmse_diff_high"] < 0)
        out.append(row)
    return pd.DataFrame(out)
