"""An outside model beside the pipeline's own, on one finished result folder.

The side-by-side benchmark commands (``bench.autoemulate``, ``bench.svgp``) fit a
peer from another library on the inputs and training rows of a result folder
``results/<study>/<dataset>/repeat_<r>``, predict its test rows, and score it
against the pipeline's own test predictions (every method's final model and the
named peers) with the paired by-run bootstrap intervals of the pipeline's tables
(:class:`wheelgp.evaluate.intervals.RunBootstrap`). This module holds what they
share: reading the folder, the comparison table and its text.
"""

from __future__ import annotations

import glob
import os

import numpy as np
import pandas as pd

from wheelgp.evaluate.intervals import bootstrap_from_predictions, format_interval
from wheelgp.evaluate.models import design_matrix
from wheelgp.gp.fit import subsample_rows
from wheelgp.io import read_json

#: The pipeline's peer compared by default: the SE-ARD GP.
PEER = "se_ard"
#: Metrics of the report, in order.
REPORT_METRICS = ("rmse", "r2", "nlpd", "coverage95")


def repeat_inputs(repeat_dir) -> dict:
    """What the pipeline's GPs saw in one result folder ``results/<study>/<dataset>/repeat_<r>``.

    Returns a dict: ``features``, ``target``, the ``train``/``test`` split tables,
    ``X_train, y_train, X_test, y_test`` (the features' columns, in order),
    ``train_subsample`` and ``seed`` (the evaluation stage's: from the first
    method's ``fitted.json``, so the seeded training rows are the ones its GPs
    fitted) and ``methods`` (every method with test predictions).
    """
    chosen = read_json(os.path.join(repeat_dir, "features", "features.json"))
    features, target = list(chosen["features"]), chosen["target"]
    frames = {
        s: pd.read_parquet(os.path.join(repeat_dir, "split", f"{s}.parquet"))
        for s in ("train", "test")
    }
    methods = sorted(
        os.path.basename(os.path.dirname(p))
        for p in glob.glob(os.path.join(repeat_dir, "evaluate", "*", "predictions.parquet"))
    )
    if not methods:
        raise ValueError(f"bench: {repeat_dir} has no evaluate/<method>/predictions")
    fitted = read_json(os.path.join(repeat_dir, "evaluate", methods[0], "fitted.json"))
    out = {
        "features": features,
        "target": target,
        "train": frames["train"],
        "test": frames["test"],
        "train_subsample": fitted.get("train_subsample"),
        "seed": int(fitted.get("random_state", 0)),
        "methods": methods,
    }
    for split in ("train", "test"):
        out[f"X_{split}"], out[f"y_{split}"] = design_matrix(frames[split], features, target, split)
    return out


def training_rows(n_rows: int, rows: int | None, seed: int) -> np.ndarray:
    """The seeded training rows of a fit on ``rows`` rows (every row for ``None``), as the
    evaluation stage draws them (:func:`wheelgp.evaluate.models.subsample_rows`)."""
    return subsample_rows(n_rows, rows, seed)


def pipeline_predictions(repeat_dir, methods, peers=(PEER,)) -> pd.DataFrame:
    """The pipeline's test predictions to compare: each method's final model (entry
    ``<method>``) and the peers named in ``peers`` (default the SE-ARD GP), in the long
    layout of the tables."""
    frames = []
    for method in methods:
        p = pd.read_parquet(os.path.join(repeat_dir, "evaluate", method, "predictions.parquet"))
        frames.append(p[p["model"] == "final"].assign(model=method))
    table = pd.read_parquet(os.path.join(repeat_dir, "peers", "predictions.parquet"))
    frames.append(table[table["model"].isin(peers)])
    columns = ["model", "run_id", "step", "y", "mean", "std"]
    return pd.concat([f[columns] for f in frames], ignore_index=True)


def comparison(
    predictions: pd.DataFrame, n_train: dict, prefix: str, intervals: dict | None = None
) -> pd.DataFrame:
    """Every entry's test metrics, and each entry named ``prefix...`` (the benchmark's
    own fits) minus every other entry.

    ``predictions``: the long table of every entry (``model, run_id, step, y, mean,
    std``); ``n_train``: entry -> the training rows it fitted. Returns one row per
    (entry, reference): ``entry, n_train, reference`` (empty for the entry's own
    metrics) and per metric of :data:`REPORT_METRICS` ``value, low, high`` columns
    (``<metric>``, ``<metric>_low``, ``<metric>_high``): the entry's metric, or the
    paired difference entry minus reference on the same resampled test runs.
    """
    options = {"resamples": 2000, "seed": 0, "level": 0.95, **(intervals or {})}
    boot = bootstrap_from_predictions(
        predictions, options["resamples"], options["seed"], options["level"]
    )
    rows = []
    entries = list(boot.points)
    for entry in entries:
        rows.append(_row(entry, n_train, "", boot.intervals(entry)))
    for entry in (e for e in entries if e.startswith(prefix)):
        for reference in (e for e in entries if e != entry):
            rows.append(_row(entry, n_train, reference, boot.difference(entry, reference)))
    out = pd.DataFrame(rows)
    out.attrs["n_test_runs"] = boot.n_runs
    return out


def _row(entry, n_train, reference, frame):
    row = {"entry": entry, "n_train": int(n_train.get(entry, -1)), "reference": reference}
    values = frame.set_index("metric")
    for metric in REPORT_METRICS:
        for column, key in (
            ("value", metric),
            ("low", f"{metric}_low"),
            ("high", f"{metric}_high"),
        ):
            row[key] = float(values.loc[metric, column])
    return row


def report(table: pd.DataFrame) -> str:
    """The comparison as text: each metric as ``value [low, high]``; a difference's verdict."""
    shown = pd.DataFrame({"entry": table["entry"], "n_train": table["n_train"]})
    shown["minus"] = table["reference"]
    for metric in REPORT_METRICS:
        cells = []
        for value, low, high, reference in zip(
            table[metric],
            table[f"{metric}_low"],
            table[f"{metric}_high"],
            table["reference"],
            strict=True,
        ):
            cell = format_interval(value, low, high)
            if reference and metric in ("rmse", "nlpd") and np.isfinite(low):
                cell += " better" if high < 0 else " worse" if low > 0 else " level"
            cells.append(cell)
        shown[metric] = cells
    return shown.to_string(index=False)


def pipeline_rows(repeat_dir, methods, peers=(PEER,)) -> dict[str, int]:
    """The training rows each entry of :func:`pipeline_predictions` fitted (its metrics)."""
    rows = {}
    for method in methods:
        metrics = pd.read_parquet(os.path.join(repeat_dir, "evaluate", method, "metrics.parquet"))
        rows[method] = int(metrics.loc[metrics["model"] == "final", "n_train"].iloc[0])
    metrics = pd.read_parquet(os.path.join(repeat_dir, "peers", "metrics.parquet"))
    for peer in peers:
        rows[peer] = int(metrics.loc[metrics["model"] == peer, "n_train"].iloc[0])
    return rows
