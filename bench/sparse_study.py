"""Sparse GPs on every training row vs exact GPs on the subsample vs HGB, on default-study data.

``python -m bench.sparse_study`` simulates the default study's
datasets (TerRA-like 200 runs, SCM-like 80; the default feature filter and
split, as ``wheelgp.evaluate.bench``), hands each kernel over as the search
would (fitted on the seeded training subsample), and fits the evaluation
stage's models with the default settings: the exact basic/found/final
models on ``train_subsample`` rows and their sparse refits on every training
row (:func:`wheelgp.evaluate.evaluate.on_all_rows`), plus gradient-boosted
trees on every row. It prints test RMSE and NLPD of each, and the
differences sparse final − exact final and sparse final − HGB with 95 %
by-run bootstrap intervals (test runs resampled with replacement, 2000
draws): a difference is a claim only when its interval excludes zero.
Run it with one thread, as the pipeline's jobs run:
``OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python -m bench.sparse_study``.
Timings are CPU seconds of this process.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
import pandas as pd

from wheelgp.evaluate.metrics import log_predictive_density

DEFAULT_KERNELS = (
    "Constant * RBF + White",
    "Constant * RBF(ard) + DotProduct + White",
)


def _per_run(y, mean, std, runs):
    """Per test run: sum of squared errors, sum of NLPD terms and the row count."""
    frame = pd.DataFrame(
        {
            "run": runs,
            "se": (y - mean) ** 2,
            "nlpd": -log_predictive_density(y, mean, std),
        }
    )
    grouped = frame.groupby("run", sort=True)
    return (
        grouped["se"].sum().to_numpy(),
        grouped["nlpd"].sum().to_numpy(),
        grouped.size().to_numpy(),
    )


def _interval(a, b, draws=2000, seed=0):
    """95 % by-run bootstrap interval of RMSE and NLPD differences a − b."""
    rng = np.random.default_rng(seed)
    n_runs = len(a[2])
    idx = rng.integers(n_runs, size=(draws, n_runs))
    out = {}
    for key in ("rmse", "nlpd"):
        counts = a[2][idx].sum(1)
        if key == "rmse":
            diff = np.sqrt(a[0][idx].sum(1) / counts) - np.sqrt(b[0][idx].sum(1) / counts)
            point = np.sqrt(a[0].sum() / a[2].sum()) - np.sqrt(b[0].sum() / b[2].sum())
        else:
            diff = a[1][idx].sum(1) / counts - b[1][idx].sum(1) / counts
            point = a[1].sum() / a[2].sum() - b[1].sum() / b[2].sum()
        low, high = np.quantile(diff, [0.025, 0.975])
        out[key] = f"{point:+.3f} [{low:+.3f}, {high:+.3f}]"
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--terra-runs", type=int, default=200)
    parser.add_argument("--scm-runs", type=int, default=80)
    parser.add_argument("--kernel", action="append", help="kernel string (repeatable)")
    parser.add_argument("--datasets", nargs="*", default=["terra", "scm"])
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")

    from bench.evaluate import study_splits
    from wheelgp.contract import RUN_ID, TARGET
    from wheelgp.evaluate import resolve_settings
    from wheelgp.evaluate.evaluate import Deployment, fit_models, on_all_rows
    from wheelgp.evaluate.models import design_matrix
    from wheelgp.evaluate.peers import fit_peer, predict_peer
    from wheelgp.evaluate.settings import beyond_exact_limit
    from wheelgp.gp.fit import fit_gp, predict_gp, subsample_rows
    from wheelgp.kernels import KernelExpr, parse_kernel

    settings = resolve_settings({})
    print(f"sparse settings: {settings['sparse']}")
    runs = {"terra": args.terra_runs, "scm": args.scm_runs}
    rows = []
    for fidelity in args.datasets:
        (train, validation, test), features = study_splits(fidelity, runs[fidelity])
        X_all, y_all = design_matrix(train, features, TARGET, "train")
        X_val, y_val = design_matrix(validation, features, TARGET, "validation")
        X_test, y_test = design_matrix(test, features, TARGET, "test")
        test_runs = test[RUN_ID].to_numpy()
        subset = subsample_rows(len(y_all), settings["train_subsample"], 0)
        hgb = fit_peer("hgb", X_all, y_all, X_val, y_val, settings)
        hgb_stats = _per_run(y_test, *predict_peer(hgb, X_test), test_runs)
        print(f"{fidelity}: {len(y_all)} training rows, {len(set(test_runs))} test runs")
        if not beyond_exact_limit(len(y_all), settings):
            print("  not above sparse.exact_row_limit: the models stay exact; nothing to compare")
            continue
        for text in args.kernel or DEFAULT_KERNELS:
            found = fit_gp(parse_kernel(text), X_all[subset], y_all[subset])
            expr = KernelExpr.from_sklearn(found.kernel_)
            start = time.process_time()
            exact, _ = fit_models(expr, X_all[subset], y_all[subset], X_val, y_val, settings, 0)
            exact_s = time.process_time() - start
            start = time.process_time()
            models = on_all_rows(exact, Deployment(X_all, y_all, settings, 0))
            sparse_s = time.process_time() - start
            stats = {}
            for name in ("final", "final_exact", "basic", "basic_exact"):
                mean, std = predict_gp(models[name], X_test)
                stats[name] = _per_run(y_test, mean, std, test_runs)
            for name, s in (*stats.items(), ("hgb", hgb_stats)):
                rows.append(
                    {
                        "dataset": fidelity,
                        "kernel": text,
                        "model": name,
                        "n_train": models[name].n_train if name in models else hgb.n_train,
                        "rmse": float(np.sqrt(s[0].sum() / s[2].sum())),
                        "nlpd": float(s[1].sum() / s[2].sum()),
                    }
                )
            vs_exact = _interval(stats["final"], stats["final_exact"])
            vs_hgb = _interval(stats["final"], hgb_stats)
            print(
                f"  {text}: exact models {exact_s:.1f} s, sparse refits {sparse_s:.1f} s CPU\n"
                f"    sparse final - exact final: RMSE {vs_exact['rmse']}, "
                f"NLPD {vs_exact['nlpd']}\n"
                f"    sparse final - HGB (all rows): RMSE {vs_hgb['rmse']}, NLPD {vs_hgb['nlpd']}",
                flush=True,
            )
    print()
    print(pd.DataFrame(rows).to_string(index=False, float_format=lambda v: f"{v:.3f}"))


if __name__ == "__main__":
    main()
