"""AR1 of the multi-fidelity stage beside emukit's linear multi-fidelity model.

``python -m bench.multifidelity [--results results] [--low terra]
[--high scm] [--high-runs 10] [--seed 0] [--rows 300] [--repeat 0]`` reads a
finished study's split tables, feature lists and search kernels (the multi-fidelity
rule's inputs) and fits, on the same rows:

* ``wheelgp AR1``: :class:`wheelgp.multifidelity.models.AR1` on the
  low-fidelity GP, as the pipeline does (each fidelity's own features and
  search kernel; ``--rows`` rows per fidelity);
* ``wheelgp single GP``: the high-fidelity GP alone;
* ``emukit linear MF``: ``GPyLinearMultiFidelityModel`` with a
  ``LinearMultiFidelityKernel`` of two RBF-ARD kernels (Kennedy & O'Hagan's
  joint AR1, fitted on both fidelities at once), on the inputs the two
  datasets share, standardised, and the target standardised with one
  transform for both fidelities (which keeps the linear link).

The low fidelity is every low-fidelity training run except the high-fidelity
test scenarios; the high fidelity is the first ``--high-runs`` training runs
of the ``--seed`` permutation (the pipeline's nested subsets). It prints test
RMSE, NLPD and fit seconds side by side. emukit and GPy are benchmark-only
peers (``bench/requirements.txt``), never pipeline dependencies; run this
with an interpreter that has them (``pip install -r bench/requirements.txt`` in a
separate virtual environment).
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd


def _load(results: Path, name: str, repeat: int, method: str | None):
    root = results / name / f"repeat_{repeat}"
    features = json.loads((root / "features" / "features.json").read_text())
    infos = {
        p.parent.name: json.loads(p.read_text())
        for p in sorted((root / "search").glob("*/info.json"))
    }
    if not infos:
        raise SystemExit(f"bench: no search results under {root / 'search'}")
    from wheelgp.multifidelity.study import choose_kernel_method

    method = method or choose_kernel_method({m: i.get("chosen_val_rmse") for m, i in infos.items()})
    kernel = json.loads((root / "search" / method / "kernel.json").read_text())
    splits = {
        s: pd.read_parquet(root / "split" / f"{s}.parquet") for s in ("train", "validation", "test")
    }
    return features["features"], features["target"], kernel, method, splits


def _scores(y, mean, std):
    from wheelgp.evaluate.metrics import nlpd, rmse

    return rmse(y, mean), nlpd(y, mean, np.maximum(std, 1e-12))


def _emukit_linear_mf(low_rows, high_rows, test, shared, target):
    """emukit's linear multi-fidelity model (two SE-ARD kernels, inputs ``shared`` scaled
    and the target standardised on both fidelities' rows): test mean, std and rho."""
    import GPy
    from emukit.model_wrappers.gpy_model_wrappers import GPyMultiOutputWrapper
    from emukit.multi_fidelity.convert_lists_to_array import (
        convert_x_list_to_array,
        convert_xy_lists_to_arrays,
    )
    from emukit.multi_fidelity.kernels import LinearMultiFidelityKernel
    from emukit.multi_fidelity.models import GPyLinearMultiFidelityModel
    from sklearn.preprocessing import StandardScaler

    scaler = StandardScaler().fit(np.vstack([low_rows[shared], high_rows[shared]]))
    y_all = np.concatenate([low_rows[target], high_rows[target]])
    y_mean, y_std = float(y_all.mean()), float(y_all.std())
    X_list = [
        scaler.transform(low_rows[shared].to_numpy(float)),
        scaler.transform(high_rows[shared].to_numpy(float)),
    ]
    Y_list = [
        ((r[target].to_numpy(float) - y_mean) / y_std)[:, None] for r in (low_rows, high_rows)
    ]
    X_train, Y_train = convert_xy_lists_to_arrays(X_list, Y_list)
    d = len(shared)
    kernel = LinearMultiFidelityKernel([GPy.kern.RBF(d, ARD=True), GPy.kern.RBF(d, ARD=True)])
    gpy_model = GPyLinearMultiFidelityModel(X_train, Y_train, kernel, n_fidelities=2)
    model = GPyMultiOutputWrapper(
        gpy_model, 2, n_optimization_restarts=1, verbose_optimization=False
    )
    model.optimize()
    X_test = scaler.transform(test[shared].to_numpy(float))
    X_test = convert_x_list_to_array([X_test, X_test])[len(X_test) :]
    mean, var = model.predict(X_test)
    mean = mean[:, 0] * y_std + y_mean
    std = np.sqrt(np.maximum(var[:, 0], 0)) * y_std
    return mean, std, float(np.ravel(gpy_model.kern.scale.values)[0])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.multifidelity", description=__doc__)
    parser.add_argument("--results", type=Path, default=Path("results/default"))
    parser.add_argument("--low", default="terra")
    parser.add_argument("--high", default="scm")
    parser.add_argument("--high-runs", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rows", type=int, default=300, help="GP rows per fidelity")
    parser.add_argument("--repeat", type=int, default=0, help="split repeat")
    parser.add_argument("--method", default=None, help="search method (default: best)")
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore")
    try:
        import emukit.multi_fidelity  # noqa: F401
        import GPy  # noqa: F401
    except ImportError as error:
        raise SystemExit(
            f"bench: emukit and GPy are needed ({error}); "
            "pip install -r bench/requirements.txt in a separate environment"
        ) from None
    from wheelgp.gp.fit import fit_gp, predict_gp, subsample_rows
    from wheelgp.multifidelity.models import AR1, LowFidelityGP
    from wheelgp.multifidelity.pairing import low_fidelity_runs, nested_run_subsets

    low_features, target, low_kernel, low_method, low = _load(
        args.results, args.low, args.repeat, args.method
    )
    high_features, _, high_kernel, high_method, high = _load(
        args.results, args.high, args.repeat, args.method
    )
    test = high["test"]
    low_runs = low_fidelity_runs(low["train"]["run_id"].unique(), test["run_id"].unique())
    low_rows = low["train"][low["train"]["run_id"].isin(low_runs)].reset_index(drop=True)
    low_rows = low_rows.iloc[subsample_rows(len(low_rows), args.rows, 0)]
    runs = nested_run_subsets(high["train"]["run_id"].unique(), [args.high_runs], args.seed)
    high_rows = high["train"][high["train"]["run_id"].isin(runs[args.high_runs])]
    high_rows = high_rows.iloc[subsample_rows(len(high_rows), args.rows, [0, args.seed])]
    y_test = test[target].to_numpy(float)
    print(
        f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; "
        f"low {args.low}: {len(low_runs)} runs, {len(low_rows)} rows ({low_method} kernel); "
        f"high {args.high}: {args.high_runs} runs, {len(high_rows)} rows ({high_method} kernel); "
        f"test: {test['run_id'].nunique()} runs, {len(test)} rows"
    )
    rows = []

    start = time.perf_counter()
    Xh, yh = high_rows[high_features].to_numpy(float), high_rows[target].to_numpy(float)
    single = fit_gp(high_kernel, Xh, yh)
    seconds = time.perf_counter() - start
    rows.append(
        (
            "wheelgp single GP",
            *_scores(y_test, *predict_gp(single, test[high_features].to_numpy(float))),
            seconds,
        )
    )

    start = time.perf_counter()
    low_gp = LowFidelityGP.fit(
        low_kernel, low_rows[low_features].to_numpy(float), low_rows[target].to_numpy(float)
    )
    m_high = low_gp.predict(high_rows[low_features].to_numpy(float))[0]
    ar1 = AR1(high_kernel).fit(Xh, yh, m_high)
    seconds = time.perf_counter() - start
    mt, vt = low_gp.predict(test[low_features].to_numpy(float))
    rho, rho_std = ar1.rho_posterior()
    rows.append(
        (
            "wheelgp AR1",
            *_scores(y_test, *ar1.predict(test[high_features].to_numpy(float), mt, vt)),
            seconds,
        )
    )

    shared = [c for c in high_features if c in low_features]
    start = time.perf_counter()
    mean, std, emukit_rho = _emukit_linear_mf(low_rows, high_rows, test, shared, target)
    seconds = time.perf_counter() - start
    rows.append(("emukit linear MF", *_scores(y_test, mean, std), seconds))

    print("| model | test RMSE | test NLPD | fit seconds |\n| --- | --- | --- | --- |")
    for name, r, n, s in rows:
        print(f"| {name} | {r:.3f} | {n:.3f} | {s:.1f} |")
    print(
        f"rho: wheelgp AR1 {rho[0]:.3f} +- {rho_std[0]:.3f}; "
        f"emukit {emukit_rho:.3f} (standardised target)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
