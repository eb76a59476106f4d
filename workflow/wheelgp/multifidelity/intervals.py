"""By-run bootstrap intervals of the multi-fidelity curve.

Rows of one run are one trajectory, so the test set is resampled by run: a
resample draws test runs with replacement and every model, seed and subset
size is scored on the same draw, which makes the differences paired. A
point's score is the mean over seeds (the seeds draw different subsets of
high-fidelity training runs) of the per-seed test RMSE / NLPD; the interval
is the percentile interval of that mean over resamples. The interval
therefore covers the test-run sampling; the spread over subset draws is
reported beside it (``rmse_seed_sd``).

The run weights, per-run statistics and percentile intervals are those of
:mod:`wheelgp.evaluate.intervals` (the seeds are stacked score columns on
the same weights); only the mean over seeds is this module's own.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from wheelgp.evaluate.compare import bootstrap_weights, percentile_interval
from wheelgp.evaluate.intervals import metrics_from_sums, resampled_metrics, statistic_names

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

#: The model every other model of the curve is compared with: the high-fidelity GP alone.
REFERENCE = "single_gp"

#: The per-run table's columns for the statistics of
#: :func:`wheelgp.evaluate.intervals.run_sums` (95 % coverage only).
SUM_COLUMNS = {"n": "n_rows", "sse": "sse", "sum_nll": "nlpd_sum", "coverage95": "inside95"}
_LEVELS = (0.95,)


def _run_sums(per_run: pd.DataFrame, runs: list, seeds: list) -> np.ndarray:
    """The library's per-run sums of one curve point, shape ``(seeds, runs, S)``.

    The per-run table keeps no absolute errors nor target sums, so those
    statistics (and MAE and R^2 from them) are NaN; RMSE, NLPD and coverage
    are complete.
    """
    table = per_run.set_index(["seed", "run_id"])
    table = table.reindex(pd.MultiIndex.from_product([seeds, runs], names=["seed", "run_id"]))
    names = statistic_names(_LEVELS)
    sums = np.full((len(seeds), len(runs), len(names)), np.nan)
    for name, column in SUM_COLUMNS.items():
        sums[..., names.index(name)] = table[column].to_numpy(float).reshape(len(seeds), -1)
    return sums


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
    weights = bootstrap_weights(len(runs), n_bootstrap, seed)

    def interval(samples):
        return percentile_interval(samples, len(runs), level)

    scores = {}
    for (model, size), group in per_run.groupby(["model", "n_high_runs"], sort=True):
        sums = _run_sums(group, runs, seeds)
        per_seed = metrics_from_sums(sums.sum(axis=1), _LEVELS)  # (seeds,)
        boot = resampled_metrics(weights, sums, _LEVELS)  # (seeds, B): same weights per seed
        scores[model, int(size)] = {
            "rmse": float(per_seed["rmse"].mean()),
            "nlpd": float(per_seed["nlpd"].mean()),
            "coverage95": float(per_seed["coverage95"].mean()),
            "boot_rmse": boot["rmse"].mean(axis=0),
            "boot_nlpd": boot["nlpd"].mean(axis=0),
            "rmse_seed_sd": float(np.std(per_seed["rmse"])) if len(seeds) > 1 else 0.0,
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
        row["rmse_low"], row["rmse_high"] = interval(s["boot_rmse"])
        row["nlpd"] = s["nlpd"]
        row["nlpd_low"], row["nlpd_high"] = interval(s["boot_nlpd"])
        row["coverage95"] = s["coverage95"]
        row["rmse_seed_sd"] = s["rmse_seed_sd"]
        if ref is None:
            for key in ("rmse_ratio", "rmse_diff", "nlpd_diff"):
                row[key] = row[f"{key}_low"] = row[f"{key}_high"] = float("nan")
        else:
            row["rmse_ratio"] = s["rmse"] / ref["rmse"]
            row["rmse_ratio_low"], row["rmse_ratio_high"] = interval(
                s["boot_rmse"] / ref["boot_rmse"]
            )
            row["rmse_diff"] = s["rmse"] - ref["rmse"]
            row["rmse_diff_low"], row["rmse_diff_high"] = interval(
                s["boot_rmse"] - ref["boot_rmse"]
            )
            row["nlpd_diff"] = s["nlpd"] - ref["nlpd"]
            row["nlpd_diff_low"], row["nlpd_diff_high"] = interval(
                s["boot_nlpd"] - ref["boot_nlpd"]
            )
        row["beats_reference"] = bool(model != reference and row["rmse_diff_high"] < 0)
        out.append(row)
    return pd.DataFrame(out)
