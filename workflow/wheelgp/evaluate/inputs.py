"""Derived inputs against the thesis's inputs: the same models on the same runs, side by side.

One job per dataset fits a few models twice, once on the filtered features
with the derived inputs and once on the thesis's inputs (the same features
without the derived columns), on the same training subsample, and scores both
on the test runs:

* ``basic``: ``C * RBF + White`` (one length scale);
* ``se_ard`` and ``hgb``: the evaluation's peers of those names, fitted by
  :mod:`wheelgp.evaluate.peers` (the SE-ARD GP with its restarts on the GP
  subsample; the trees on every training row, their grid point chosen and
  early-stopped on the peers' validation rows), so both tables mean the same
  models by those names (on the derived inputs the pipeline passes the peers'
  own predictions instead of refitting them);
* ``best_search``: on the derived inputs only, the final model of the search method
  whose final model had the lowest *validation* RMSE: the evaluation's own test
  predictions of it, not refitted (the thesis inputs' searches are not run: that would
  double the study).

Every GP is the model the evaluation reports: with more training rows than
``sparse.exact_row_limit``, the exact fit on the GP subsample refitted as a
sparse GP on every training row (:func:`wheelgp.evaluate.evaluate.refit_sparse`),
on both input sets, so this table and the overall table agree on the models they
share.

For every model present on both sides, the paired by-run bootstrap interval
of (derived - thesis) RMSE and NLPD says whether the difference is real: the
same resampled test runs score both, and the difference counts only when its
95 % interval excludes zero.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from wheelgp.contract import RUN_ID, STEP
from wheelgp.evaluate.compare import N_RESAMPLES
from wheelgp.evaluate.evaluate import refit_sparse
from wheelgp.evaluate.intervals import bootstrap_from_predictions, interval_cells
from wheelgp.evaluate.models import basic_kernel, design_matrix, evaluation_protocol, run_ids
from wheelgp.evaluate.peers import fit_peer, fit_se_ard_peer, predict_peer
from wheelgp.evaluate.settings import beyond_exact_limit, resolve_settings
from wheelgp.gp.fit import fit_gp, predict_gp, subsample_rows
from wheelgp.gp.runs import RowRuns, take_rows

#: The models of the comparison, in table order.
COMPARED_MODELS = ("basic", "best_search", "se_ard", "hgb")
INPUT_SETS = ("derived", "thesis")
#: Metrics of the paired (derived - thesis) differences.
DIFFERENCES = ("rmse", "nlpd")


def thesis_columns(features: Sequence[str], derived: Sequence[str]) -> list[str]:
    """The features without the derived columns: what the thesis's pipeline would use."""
    derived = set(derived)
    return [c for c in features if c not in derived]


def best_method(fitted: Mapping[str, Mapping]) -> str | None:
    """The method whose final model scored the lowest validation RMSE in its tuning."""
    scores = {}
    for method, record in fitted.items():
        rows = record.get("tuning", [])
        chosen = [row for row in rows if row.get("chosen")]
        chosen = chosen or [row for row in rows if _same(row, record["chosen"])]
        values = [row.get("validation_rmse") for row in chosen]
        values = [v for v in values if v is not None and np.isfinite(v)]
        if values:
            scores[method] = min(values)
    return min(sorted(scores), key=scores.get) if scores else None


def _same(row: Mapping, config: Mapping) -> bool:
    return all(row.get(k) == v for k, v in config.items())


def compare_inputs(
    train: pd.DataFrame,
    validation: pd.DataFrame,
    test: pd.DataFrame,
    derived_features: Sequence[str],
    thesis_features: Sequence[str],
    target: str,
    settings: Mapping | None = None,
    random_state=0,
    peer_predictions: pd.DataFrame | None = None,
    best_predictions: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """Test predictions of every compared model on both input sets.

    Parameters
    ----------
    train, validation, test : DataFrame
        the splits (with ``run_id``, ``step``, the features and the target).
    derived_features, thesis_features : the two input sets.
    target : str
    settings : evaluation settings (the GP subsample, the peers' settings).
    random_state : int
    peer_predictions : DataFrame ``model, run_id, step, mean, std``, optional
        the evaluation's peer predictions of these test rows on the derived
        inputs (``wheelgp.evaluate.peers.evaluate_peers``, same settings and
        seed): their ``se_ard`` and ``hgb`` are the derived side's, not
        refitted (they are the same models).
    best_predictions : DataFrame ``model, run_id, step, mean, std``, optional
        the evaluation's test predictions of the best method
        (:func:`best_method`; ``wheelgp.evaluate.evaluate``): its ``final`` model is
        the derived side's ``best_search``.

    Returns
    -------
    DataFrame ``inputs, model, run_id, step, y, mean, std``: one row per test
    row and model (status failures leave the model out).
    """
    settings = resolve_settings(settings)
    val_runs = run_ids(validation)
    # the same training rows and subsample on both input sets
    rows = subsample_rows(len(train), settings["train_subsample"], random_state)
    runs = RowRuns.from_frame(train)
    gp_runs = take_rows(runs, rows)
    parts = []
    for inputs, columns in (("derived", derived_features), ("thesis", thesis_features)):
        X_all, y_all = design_matrix(train, columns, target, "train")
        X_val, y_val = design_matrix(validation, columns, target, "validation")
        X_test, y_test = design_matrix(test, columns, target, "test")
        predictions = {}
        model = fit_gp(
            basic_kernel(len(columns)),
            X_all[rows],
            y_all[rows],
            evaluation_protocol(settings),
            random_state,
            runs=gp_runs,
        )
        if model.ok and beyond_exact_limit(len(y_all), settings):
            model = refit_sparse(model, X_all, y_all, settings, random_state, runs)
        if model.ok:
            predictions["basic"] = predict_gp(model, X_test, settings["predict_chunk"])
        if inputs == "derived" and best_predictions is not None:
            predictions.update(_taken(test, best_predictions, {"final": "best_search"}))
        if inputs == "derived" and peer_predictions is not None:
            predictions.update(_taken(test, peer_predictions, {"se_ard": "se_ard", "hgb": "hgb"}))
        else:  # SE-ARD and HGB exactly as the evaluation's peers of the same names
            se_ard = fit_se_ard_peer(
                X_all, y_all, X_val, y_val, rows, settings, random_state, runs, val_runs
            )
            peers = {
                "se_ard": se_ard["se_ard"],
                "hgb": fit_peer("hgb", X_all, y_all, X_val, y_val, settings, random_state),
            }
            for name, peer in peers.items():
                if peer.ok:
                    predictions[name] = predict_peer(peer, X_test, settings["predict_chunk"])
        for name, (mean, std) in predictions.items():
            parts.append(
                pd.DataFrame(
                    {
                        "inputs": inputs,
                        "model": name,
                        RUN_ID: test[RUN_ID].to_numpy(),
                        STEP: test[STEP].to_numpy(),
                        "y": y_test,
                        "mean": mean,
                        "std": std,
                    }
                )
            )
    return pd.concat(parts, ignore_index=True)


def _taken(test: pd.DataFrame, predictions: pd.DataFrame, names: Mapping[str, str]) -> dict:
    """``{name: (mean, std)}`` on ``test``'s rows, in its order, of the models ``names``
    maps from (``model`` in ``predictions``) to (their names here)."""
    keys = test[[RUN_ID, STEP]].astype({RUN_ID: str}).reset_index(drop=True)
    out = {}
    present = set(predictions["model"])
    for model, name in names.items():
        if model not in present:
            continue
        block = predictions[predictions["model"] == model]
        block = block[[RUN_ID, STEP, "mean", "std"]].astype({RUN_ID: str})
        rows = keys.merge(block, on=[RUN_ID, STEP], how="left", validate="one_to_one")
        if rows["mean"].isna().all():
            continue  # the model's fit failed (NaN predictions) or it was not run
        if rows["mean"].isna().any():
            missing = rows.loc[rows["mean"].isna(), [RUN_ID, STEP]].iloc[0].tolist()
            raise ValueError(
                f"compare inputs: the predictions of {model!r} miss test row "
                f"(run_id, step) = {tuple(missing)}"
            )
        out[name] = (rows["mean"].to_numpy(float), rows["std"].to_numpy(float))
    return out


def time_series_runs(predictions: pd.DataFrame, n: int = 3) -> list:
    """Test runs to draw over time: the smallest, median and largest force spread."""
    spread = predictions.groupby(RUN_ID)["y"].std().sort_values(kind="stable")
    picks = np.unique(np.linspace(0, len(spread) - 1, n).round().astype(int))
    return [spread.index[i] for i in picks]


#: Metrics of the comparison table, each with its by-run interval (``<metric>_low/_high``).
TABLE_METRICS = ("rmse", "mae", "r2", "nlpd", "coverage95")


def inputs_table(predictions: pd.DataFrame, seed: int = 0) -> pd.DataFrame:
    """Metrics per (model, inputs) with their intervals and the paired (derived - thesis) ones.

    One by-run bootstrap (:func:`~wheelgp.evaluate.intervals.bootstrap_from_predictions`)
    resamples the same test runs for every model and input set, so each
    metric's interval and each difference's come from the same draws.

    Returns
    -------
    DataFrame ``model, inputs``, then per metric of :data:`TABLE_METRICS` its
    value on all test rows and ``<metric>_low/_high``, then
    ``rmse_vs_thesis(_low/_high), nlpd_vs_thesis(_low/_high), derived_better``
    (only on derived rows: ``yes`` when both intervals lie below zero, ``no``
    when one lies above, ``not significant`` otherwise).
    """
    keyed = predictions.assign(model=predictions["model"] + "|" + predictions["inputs"])
    boot = bootstrap_from_predictions(keyed, N_RESAMPLES, seed)
    rows = []
    for model in COMPARED_MODELS:
        for inputs in INPUT_SETS:
            key = f"{model}|{inputs}"
            if key not in boot.points:
                continue
            row = {"model": model, "inputs": inputs}
            intervals = boot.intervals(key).set_index("metric")
            for metric in TABLE_METRICS:
                row[metric] = float(intervals.loc[metric, "value"])
                row[f"{metric}_low"] = float(intervals.loc[metric, "low"])
                row[f"{metric}_high"] = float(intervals.loc[metric, "high"])
            reference = f"{model}|thesis"
            if inputs == "derived" and reference in boot.points:
                diff = boot.difference(key, reference).set_index("metric")
                for metric in DIFFERENCES:
                    row[f"{metric}_vs_thesis"] = float(diff.loc[metric, "value"])
                    row[f"{metric}_vs_thesis_low"] = float(diff.loc[metric, "low"])
                    row[f"{metric}_vs_thesis_high"] = float(diff.loc[metric, "high"])
                highs = [row[f"{m}_vs_thesis_high"] for m in DIFFERENCES]
                lows = [row[f"{m}_vs_thesis_low"] for m in DIFFERENCES]
                row["derived_better"] = (
                    "yes" if max(highs) < 0 else ("no" if max(lows) > 0 else "not significant")
                )
            rows.append(row)
    return pd.DataFrame(rows)


def inputs_markdown_frame(table: pd.DataFrame) -> pd.DataFrame:
    """The table as printed: every metric and difference as ``value [low, high]``."""
    out = table.drop(columns=[c for c in table.columns if c.endswith(("_low", "_high"))]).astype(
        object
    )
    for column in [*TABLE_METRICS, *(f"{m}_vs_thesis" for m in DIFFERENCES)]:
        if column in table:
            out[column] = interval_cells(table, column, missing="")
    return out
