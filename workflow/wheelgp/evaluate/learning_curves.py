"""Test score against training-set size (the thesis's Figures 3.12/3.13).

For each seed, the training rows are put in a seeded random order and the
GP is fitted on the first ``size`` rows for every size in
``learning_curve.sizes``, so the subsets of one seed are nested and a
curve's steps show the value of more data rather than of other data. Every
fit starts from the final model's tuned hyperparameters and fit options
(without restarts: the start already is a tuned optimum, and restarts would
multiply the cost by the number of sizes times seeds) and is scored on the
whole test set.

When the training split has more rows than ``sparse.exact_row_limit``, the
curve goes on past the exact sizes with sparse GPs (:mod:`wheelgp.sparse`,
same start and options) at ``learning_curve.sparse_sizes`` and at every
training row, for the first seed only (each such point costs seconds); the
``model_kind`` and ``inducing`` columns say which model gave each point.

The thesis plots "what part of the performance can be recreated using the
given size": here ``fraction_of_full`` = R^2 / R^2_full, with R^2_full the
mean test R^2 over seeds at the largest size (every training row when the
sparse points are there).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np
import pandas as pd

from wheelgp.evaluate.metrics import r2, rmse
from wheelgp.evaluate.models import design_matrix
from wheelgp.evaluate.settings import beyond_exact_limit, resolve_settings
from wheelgp.gp.fit import (
    DEFAULT_JITTER,
    PROTOCOL,
    FitConfig,
    as_sklearn_kernel,
    fit_gp,
    fit_sparse,
    jitter_from,
    subsample_rows,
    with_length_scale_floor,
    with_noise_floor,
)
from wheelgp.gp.runs import RowRuns, take_rows

#: Columns of the tidy learning-curve table.
CURVE_COLUMNS = (
    "size",
    "seed",
    "model_kind",
    "inducing",
    "status",
    "r2",
    "rmse",
    "fraction_of_full",
)


def final_model_spec(kernel_expr, fitted: Mapping) -> tuple[object, FitConfig, float]:
    """The final model's kernel (tuned hyperparameters), fit options and diagonal jitter.

    Parameters
    ----------
    kernel_expr : KernelExpr, its JSON dict, or an sklearn kernel
        the method's kernel; the structure the final model was fitted with is
        ``fitted["final_kernel"]`` where recorded (another entry of the search's
        path, :func:`~wheelgp.evaluate.evaluate.fit_models`), else this.
    fitted : mapping
        the ``fitted`` dict of ``evaluate_method``.
    """
    kernel_expr = fitted.get("final_kernel") or kernel_expr
    final = fitted["models"]["final"]
    config = FitConfig(**final["config"])
    n_features = len(fitted["feature_columns"])
    kernel = with_noise_floor(as_sklearn_kernel(kernel_expr, n_features), config.noise_floor)
    kernel = with_length_scale_floor(kernel, config.length_scale_floor)
    if final.get("status") == "ok":
        kernel = kernel.clone_with_theta(np.asarray(final["theta"], dtype=float))
    return kernel, config, float(final.get("alpha", DEFAULT_JITTER[0]))


def curve_sizes(sizes: Sequence[int], n_rows: int) -> list[int]:
    """``sizes`` capped at ``n_rows``, sorted, duplicates removed."""
    return sorted({min(int(s), n_rows) for s in sizes})


def sparse_curve_sizes(settings: Mapping, n_rows: int, exact_sizes: Sequence[int]) -> list[int]:
    """Sizes of the sparse points: none unless ``n_rows`` exceeds ``sparse.exact_row_limit``;
    then the ``learning_curve.sparse_sizes`` above the exact sizes and below ``n_rows``,
    and ``n_rows`` itself."""
    if not beyond_exact_limit(n_rows, settings):
        return []
    largest = max(exact_sizes)
    inner = {int(s) for s in settings["learning_curve"]["sparse_sizes"] if largest < s < n_rows}
    return sorted(inner | {n_rows})


def learning_curve(
    kernel,
    train: pd.DataFrame,
    test: pd.DataFrame,
    feature_columns: Sequence[str],
    target: str,
    settings: Mapping | None = None,
    config: FitConfig = PROTOCOL,
    random_state=0,
    alpha: float | None = None,
) -> pd.DataFrame:
    """Test R^2 of the GP fitted on growing seeded subsets of the training split.

    Parameters
    ----------
    kernel : sklearn kernel or KernelExpr
        the kernel and its starting hyperparameters (see :func:`final_model_spec`).
    train, test : DataFrame with ``feature_columns`` and ``target``
    feature_columns : sequence of str
    target : str
    settings : evaluation settings; ``learning_curve.sizes`` and ``.seeds`` are used.
    config : FitConfig
        fit options; ``n_restarts`` is set to 0.
    random_state : int
        seed ``i`` orders the rows with ``SeedSequence([random_state, i])``.
    alpha : float, optional
        the final model's diagonal jitter: the first rung of every fit's ladder.

    Returns
    -------
    DataFrame with columns ``size, seed, model_kind, inducing, status, r2, rmse,
    fraction_of_full``, one row per (size, seed), sorted by size then seed.
    """
    settings = resolve_settings(settings)
    X_train, y_train = design_matrix(train, feature_columns, target, "train")
    X_test, y_test = design_matrix(test, feature_columns, target, "test")
    sizes = curve_sizes(settings["learning_curve"]["sizes"], len(y_train))
    config = replace(config, n_restarts=0)
    kernel = as_sklearn_kernel(kernel, X_train.shape[1])
    jitter = jitter_from(alpha)
    sparse_sizes = sparse_curve_sizes(settings, len(y_train), sizes)
    runs = RowRuns.from_frame(train)
    chunk = settings["predict_chunk"]
    rows = []
    for seed in range(settings["learning_curve"]["seeds"]):
        order = subsample_rows(
            len(y_train), None, np.random.SeedSequence([random_state, seed]), nested=True
        )
        points = [(size, "exact") for size in sizes]
        if seed == 0:
            points += [(size, "sparse") for size in sparse_sizes]
        for size, kind in points:
            subset = np.sort(order[:size]) if kind == "sparse" else order[:size]
            subset_runs = take_rows(runs, subset)
            if kind == "sparse":
                model = fit_sparse(
                    kernel,
                    X_train[subset],
                    y_train[subset],
                    config,
                    settings["sparse"],
                    random_state,
                    runs=subset_runs,
                )
            else:
                model = fit_gp(
                    kernel,
                    X_train[subset],
                    y_train[subset],
                    config,
                    random_state,
                    jitter,
                    runs=subset_runs,
                )
            row = {"size": size, "seed": seed, "model_kind": kind, "inducing": model.inducing}
            row["status"] = model.status
            if model.ok:
                # only the mean is scored; chunking keeps the cross-covariance small
                mean = np.concatenate(
                    [
                        model.pipeline.predict(X_test[i : i + chunk])
                        for i in range(0, len(y_test), chunk)
                    ]
                )
                row.update(r2=r2(y_test, mean), rmse=rmse(y_test, mean))
            else:
                row.update(r2=float("nan"), rmse=float("nan"))
            rows.append(row)
    curve = pd.DataFrame(rows)
    curve["inducing"] = curve["inducing"].astype("Int64")
    full = curve.loc[curve["size"] == max([*sizes, *sparse_sizes]), "r2"].mean()
    # a non-positive full-size R^2 makes the ratio meaningless (and sign-flipped)
    curve["fraction_of_full"] = curve["r2"] / full if full > 0 else float("nan")
    return curve[list(CURVE_COLUMNS)].sort_values(["size", "seed"], ignore_index=True)
