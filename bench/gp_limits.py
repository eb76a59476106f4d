"""What limits the plain SE-ARD GP on a study's splits: rows, inducing points, noise, slip history.

``python -m bench.gp_limits --results results --dataset terra`` reads
one split repeat of a finished study (``results/<study>/<dataset>/repeat_<r>/split/``
and the feature filter's ``features/features.json``) and fits the evaluation
stage's SE-ARD peer, ``C * RBF(ARD) + White``, the way the stage fits it: by
ML-II on ``train_subsample`` seeded training rows (``peers.se_ard_restarts``
optimizer restarts), then, past ``sparse.exact_row_limit``, as a sparse GP on
every training row with ``sparse.inducing`` inducing points and the exact
fit's hyperparameters. It varies one grid at a time or all together:

* ``--subsample``: the rows ML-II sees (the hyperparameters' data);
* ``--inducing``: m of the sparse posterior on every row;
* ``--noise-floor``: the lower bound of the ``WhiteKernel`` noise level, in
  units of the standardised target's variance (``none``: the kernel's own),
  as ``evaluate.settings.tuning.noise_floor``;
* ``--lags``: slip lags added to the filtered inputs (``5,30``: ``slip_lag5``,
  ``slip_lag30``, as ``features.derived.history.lags`` would add them; empty:
  none), computed within each run on the split tables.

Every row of the result gives the validation scores first (the only ones a
choice may be made on) and the test scores beside them (reported, never used
to choose), the fitted noise level and the seconds of the fit. Run it with one
thread, as the pipeline's jobs run (``OMP_NUM_THREADS=1
OPENBLAS_NUM_THREADS=1``): two BLAS threads per process on a loaded 2-core
machine made one 600-row fit 40 times slower. docs/derived_inputs.md
("What limits the GP") reports what it measured on the default study.
"""

from __future__ import annotations

import argparse
import itertools
import json
import time
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from sklearn.gaussian_process.kernels import WhiteKernel

#: Columns of :func:`limits_grid`'s result, in order.
COLUMNS = (
    "lags",
    "n_inputs",
    "subsample",
    "noise_floor",
    "model",
    "inducing",
    "noise_level",
    "validation_rmse",
    "validation_nlpd",
    "validation_r2",
    "test_rmse",
    "test_nlpd",
    "test_r2",
    "fit_seconds",
)


def with_slip_lags(frame: pd.DataFrame, lags: Sequence[int]) -> tuple[pd.DataFrame, list[str]]:
    """``frame`` (sorted by run and step) with ``slip_lag<k>`` for every k, and their names.

    The lag is taken within each run, as the derive stage takes it
    (:func:`wheelgp.features.derived.lagged`).
    """
    from wheelgp.contract import RUN_ID, STEP
    from wheelgp.features.derived import lagged, run_starts

    if not lags:
        return frame, []
    if "slip" not in frame.columns:
        raise ValueError("gp_limits: slip lags need a 'slip' column (features.derived.slip)")
    frame = frame.sort_values([RUN_ID, STEP], kind="stable").reset_index(drop=True)
    starts = run_starts(frame)
    names = []
    for lag in lags:
        name = f"slip_lag{int(lag)}"
        frame[name] = lagged(frame["slip"].to_numpy(dtype=float), starts, int(lag))
        names.append(name)
    return frame, names


def fitted_noise_level(kernel) -> float:
    """The summed ``WhiteKernel`` noise level of a fitted kernel (NaN without one)."""
    parts = [kernel, *(v for v in kernel.get_params(deep=True).values())]
    levels = [p.noise_level for p in parts if isinstance(p, WhiteKernel)]
    return float(sum(levels)) if levels else float("nan")


def limits_grid(
    train: pd.DataFrame,
    validation: pd.DataFrame,
    test: pd.DataFrame,
    features: Sequence[str],
    target: str,
    *,
    subsamples: Sequence[int] = (600,),
    inducing: Sequence[int] = (256,),
    noise_floors: Sequence[float | None] = (None,),
    lags: Sequence[Sequence[int]] = ((),),
    settings: Mapping | None = None,
    random_state: int = 0,
) -> pd.DataFrame:
    """Validation and test scores of the SE-ARD peer over the grid (see the module docstring).

    One ``exact`` row per (lags, subsample, noise floor) and, when the training
    split has more rows than ``sparse.exact_row_limit``, one ``sparse`` row per
    inducing size started from it. ``settings`` are evaluation settings
    (``train_subsample`` and ``sparse.inducing`` are replaced by the grid).
    """
    from wheelgp.evaluate.evaluate import refit_sparse
    from wheelgp.evaluate.metrics import nlpd, r2, rmse
    from wheelgp.evaluate.models import design_matrix
    from wheelgp.evaluate.peers import fit_se_ard
    from wheelgp.evaluate.settings import beyond_exact_limit, resolve_settings
    from wheelgp.gp.fit import predict_gp, subsample_rows

    base = resolve_settings(settings)
    rows = []
    for lag_set in lags:
        frames, extra = [], []
        for frame in (train, validation, test):
            framed, extra = with_slip_lags(frame, lag_set)
            frames.append(framed)
        columns = [*features, *extra]
        X_all, y_all = design_matrix(frames[0], columns, target, "train")
        X_val, y_val = design_matrix(frames[1], columns, target, "validation")
        X_test, y_test = design_matrix(frames[2], columns, target, "test")
        sparse = beyond_exact_limit(len(y_all), base)
        for size, floor in itertools.product(subsamples, noise_floors):
            picked = subsample_rows(len(y_all), size, random_state)
            peer = fit_se_ard(X_all[picked], y_all[picked], X_val, y_val, base, random_state, floor)
            exact = peer.estimator
            fits = [("exact", None, exact)]
            if sparse and exact.ok:
                for m in inducing:
                    s = {**base, "sparse": {**base["sparse"], "inducing": int(m)}}
                    fits.append(
                        ("sparse", int(m), refit_sparse(exact, X_all, y_all, s, random_state))
                    )
            for model, m, fit in fits:
                row = {
                    "lags": ",".join(str(k) for k in lag_set),
                    "n_inputs": len(columns),
                    "subsample": len(picked),
                    "noise_floor": np.nan if floor is None else float(floor),
                    "model": model,
                    "inducing": m,
                    "fit_seconds": fit.fit_seconds,
                }
                if fit.ok:
                    row["noise_level"] = fitted_noise_level(fit.kernel_)
                    for split, X, y in (("validation", X_val, y_val), ("test", X_test, y_test)):
                        mean, std = predict_gp(fit, X, base["predict_chunk"])
                        row[f"{split}_rmse"] = rmse(y, mean)
                        row[f"{split}_nlpd"] = nlpd(y, mean, std)
                        row[f"{split}_r2"] = r2(y, mean)
                rows.append(row)
    return pd.DataFrame(rows, columns=list(COLUMNS))


def _floor(text: str) -> float | None:
    return None if text.lower() in ("none", "null", "own") else float(text)


def _lags(text: str) -> tuple[int, ...]:
    return tuple(int(k) for k in text.split(",") if k.strip())


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--results", default="results/default", help="a finished study's results/<study>/"
    )
    parser.add_argument("--dataset", required=True)
    parser.add_argument("--repeat", type=int, default=0)
    parser.add_argument("--subsample", type=int, nargs="+", default=[600])
    parser.add_argument("--inducing", type=int, nargs="+", default=[256])
    parser.add_argument("--noise-floor", type=_floor, nargs="+", default=[None])
    parser.add_argument("--lags", type=_lags, nargs="+", default=[()])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--csv", help="also write the table here")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")

    root = Path(args.results) / args.dataset / f"repeat_{args.repeat}"
    chosen = json.loads((root / "features" / "features.json").read_text())
    splits = [
        pd.read_parquet(root / "split" / f"{s}.parquet") for s in ("train", "validation", "test")
    ]
    start = time.perf_counter()
    table = limits_grid(
        *splits,
        chosen["features"],
        chosen["target"],
        subsamples=args.subsample,
        inducing=args.inducing,
        noise_floors=args.noise_floor,
        lags=args.lags,
        random_state=args.seed,
    )
    print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    print(f"{time.perf_counter() - start:.1f} s")
    if args.csv:
        table.to_csv(args.csv, index=False)


if __name__ == "__main__":
    main()
