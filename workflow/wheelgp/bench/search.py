"""Benchmarks of the kernel search: ``python -m wheelgp.bench.search``.

Parts (all by default, or pick with flags):

``--likelihood``  one log-likelihood + gradient evaluation, ours vs sklearn vs one
                  Cholesky of the same matrix, n = 500, 1000, 2000 (``--sizes``);
``--parallel``    a batch of candidate fits: two workers × one BLAS thread vs one
                  process × two BLAS threads;
``--methods``     wall time of every method with its default settings on the default
                  study (``--train``/``--val`` Parquet files and ``--target``, or
                  synthetic data of that size);
``--recovery``    structure-recovery rates over ``--seeds`` seeds.

Timings are the minimum over ``--repeats`` runs; the load average is printed
because other jobs on the machine inflate every figure.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import pandas as pd
from scipy.linalg import cholesky
from sklearn.gaussian_process import GaussianProcessRegressor
from threadpoolctl import threadpool_info, threadpool_limits

from wheelgp.gp import FastGaussianProcessRegressor
from wheelgp.kernels import parse_kernel

BENCH_KERNELS = [
    "Constant * RBF + White",
    "Constant * RBF(ard) + White",
    "Constant * Matern52(ard) + White",
    "Constant * RBF(d0) * Periodic(d1) + Constant * DotProduct(d2) + White",
    "Constant * RBF + Constant * Matern12 + Constant * Matern32 + Constant * Matern52"
    " + Constant * RationalQuadratic + Constant * Periodic(d0) + Constant * DotProduct"
    " + Constant + White",
]


def _best_of(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def _load():
    try:
        return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())
    except OSError:  # pragma: no cover
        return "load average unknown"


def likelihood_timings(sizes=(500, 1000, 2000), kernels=BENCH_KERNELS, repeats=3, d=7, seed=0):
    """DataFrame: n, kernel, k, seconds for ours / sklearn / one Cholesky, and ratios."""
    rng = np.random.default_rng(seed)
    rows = []
    for n in sizes:
        X = rng.normal(size=(n, d))
        y = np.sin(X[:, 0]) + 0.5 * X[:, 1] + 0.1 * rng.normal(size=n)
        for text in kernels:
            kernel = parse_kernel(text).to_sklearn(d)
            theta = kernel.theta
            fast = FastGaussianProcessRegressor(kernel, optimizer=None, normalize_y=True).fit(X, y)
            ref = GaussianProcessRegressor(kernel, optimizer=None, normalize_y=True).fit(X, y)
            K = kernel(X)
            K[np.diag_indices(n)] += 1e-10
            t_chol = _best_of(lambda K=K: cholesky(K, lower=True, check_finite=False), repeats)
            fast.log_marginal_likelihood(theta, True, clone_kernel=False)  # distances cached
            t_fast = _best_of(
                lambda f=fast, t=theta: f.log_marginal_likelihood(t, True, clone_kernel=False),
                repeats,
            )
            t_ref = _best_of(lambda r=ref, t=theta: r.log_marginal_likelihood(t, True), repeats)
            v_fast, g_fast = fast.log_marginal_likelihood(theta, True)
            v_ref, g_ref = ref.log_marginal_likelihood(theta, True)
            rows.append(
                {
                    "n": n,
                    "kernel": text if len(text) < 60 else text[:57] + "...",
                    "k": len(theta),
                    "cholesky_ms": 1e3 * t_chol,
                    "ours_ms": 1e3 * t_fast,
                    "sklearn_ms": 1e3 * t_ref,
                    "ours/chol": t_fast / t_chol,
                    "sklearn/chol": t_ref / t_chol,
                    "sklearn/ours": t_ref / t_fast,
                    "max_rel_diff": max(
                        abs(v_fast - v_ref) / abs(v_ref),
                        float(np.max(np.abs(g_fast - g_ref)) / np.max(np.abs(g_ref))),
                    ),
                }
            )
            print(_fmt_row(rows[-1]), flush=True)
    return pd.DataFrame(rows)


def _fmt_row(r):
    return (
        f"n={r['n']:5d} k={r['k']:2d} chol {r['cholesky_ms']:7.1f} ms | ours {r['ours_ms']:7.1f} ms"
        f" ({r['ours/chol']:4.1f}x chol) | sklearn {r['sklearn_ms']:8.1f} ms"
        f" ({r['sklearn/chol']:5.1f}x chol, {r['sklearn/ours']:4.1f}x ours)"
        f" | rel diff {r['max_rel_diff']:.0e} | {r['kernel']}"
    )


def synthetic_study(n_train=2100, n_val=600, d=7, seed=0):
    """Data of the default study's size: a smooth nonlinear function of d inputs."""
    rng = np.random.default_rng(seed)

    def draw(n):
        X = rng.normal(size=(n, d))
        f = np.sin(2 * X[:, 0]) + 0.5 * X[:, 1] + 0.3 * X[:, 2] * X[:, 3] + 0.2 * X[:, 4] ** 2
        return X, f + 0.05 * rng.normal(size=n)

    X, y = draw(n_train)
    Xv, yv = draw(n_val)
    return X, y, Xv, yv


def load_split(train, val, target):
    """Numeric feature columns (not the target, run_id or step) of two Parquet files."""
    frames = [pd.read_parquet(p) for p in (train, val)]
    features = [
        c
        for c in frames[0].columns
        if c != target
        and c not in ("run_id", "step")
        and pd.api.types.is_numeric_dtype(frames[0][c])
    ]
    out = []
    for df in frames:
        out += [df[features].to_numpy(float), df[target].to_numpy(float)]
    return (*out, features)


def parallel_timing(n=600, n_candidates=4, repeats=1):
    """Wall seconds of one batch of fits: 2 workers × 1 BLAS thread vs 1 × 2 threads."""
    from wheelgp.search.data import prepare_data
    from wheelgp.search.halving import DEFAULTS
    from wheelgp.search.runner import CandidateRunner
    from wheelgp.search.settings import resolve_settings

    X, y, Xv, yv = synthetic_study(n, 200)
    exprs = [
        parse_kernel(t)
        for t in [
            "Constant * RBF + White",
            "Constant * Matern52 + White",
            "Constant * RationalQuadratic + White",
            "Constant * Matern32 + White",
            "Constant * Matern12 + White",
            "Constant * DotProduct + Constant * RBF + White",
        ][:n_candidates]
    ]
    out = {}
    for label, n_jobs, threads in [
        ("2 workers x 1 BLAS thread", 2, 1),
        ("1 x 2 BLAS threads", 1, 2),
    ]:
        cfg = resolve_settings("bench", DEFAULTS, {"n_jobs": n_jobs, "blas_threads": threads})
        data = prepare_data(X, y, Xv, yv, n, 0)

        def run(cfg=cfg, data=data):
            with CandidateRunner("bench", data, cfg, 0, None) as runner:
                runner.fit(exprs, step=0, restarts=0)

        out[label] = _best_of(run, repeats)
        print(f"{len(exprs)} candidate fits at n={n}: {label}: {out[label]:.1f} s", flush=True)
    return out


def method_timings(X, y, Xv, yv, methods=None, random_state=0):
    from wheelgp.search import METHODS, search

    rows = []
    for method in methods or METHODS:
        t0 = time.perf_counter()
        result = search(method, X, y, Xv, yv, random_state=random_state)
        wall = time.perf_counter() - t0
        rows.append(
            {
                "method": method,
                "wall_s": wall,
                "candidates": result.info["n_candidates"],
                "failed": result.info["n_failed"],
                "n_train_used": result.info["n_train_used"],
                "val_rmse": result.info.get("chosen_val_rmse"),
                "kernel": result.info["chosen_expression"],
            }
        )
        r = rows[-1]
        print(
            f"{method:14s} {wall:6.1f} s  {r['candidates']:3d} candidates ({r['failed']} failed)"
            f"  n={r['n_train_used']}  val_rmse={r['val_rmse']:.4g}  {r['kernel']}",
            flush=True,
        )
    return pd.DataFrame(rows)


def recovery_rates(seeds=10, cases=None):
    from wheelgp.search import search
    from wheelgp.search.synthetic import recovered, sample_case

    plan = [
        ("rbf_d0_plus_linear_d1", "compositional", 100, {"max_depth": 2}),
        ("periodic_times_rbf_1d", "compositional", 120, {"max_depth": 3}),
        ("periodic_plus_linear_1d", "greedy_bic", 100, {}),
        ("periodic_plus_linear_1d", "forward_bic", 100, {}),
        ("periodic_plus_linear_1d", "compositional", 100, {"max_depth": 2}),
    ]
    rows = []
    for case, method, n, settings in plan:
        if cases and case not in cases and method not in cases:
            continue
        hits = 0
        for seed in range(seeds):
            X, y, Xv, yv, truth = sample_case(case, n, seed)
            result = search(method, X, y, Xv, yv, settings, random_state=seed)
            hits += recovered(result.kernel, truth, X.shape[1])
        rows.append({"case": case, "method": method, "n": n, "recovered": hits, "seeds": seeds})
        print(f"{case:26s} {method:14s} n={n}: recovered {hits}/{seeds}", flush=True)
    return pd.DataFrame(rows)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m wheelgp.bench.search", description=__doc__)
    parser.add_argument("--likelihood", action="store_true")
    parser.add_argument("--parallel", action="store_true")
    parser.add_argument("--methods", action="store_true")
    parser.add_argument("--recovery", action="store_true")
    parser.add_argument("--sizes", type=int, nargs="+", default=[500, 1000, 2000])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--blas-threads",
        type=int,
        default=1,
        help="BLAS threads for --likelihood (1: the search's per-worker setting, and "
        "least disturbed by other jobs on a shared machine)",
    )
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--train", help="training split (Parquet)")
    parser.add_argument("--val", help="validation split (Parquet)")
    parser.add_argument("--target", default="force_x")
    parser.add_argument("--only", nargs="+", help="methods to time (default: all)")
    args = parser.parse_args(argv)
    everything = not (args.likelihood or args.parallel or args.methods or args.recovery)
    blas = [(i["internal_api"], i["num_threads"]) for i in threadpool_info()]
    print(f"{_load()}; BLAS {blas}; {os.cpu_count()} CPUs", flush=True)
    if everything or args.likelihood:
        print(
            f"\n== one log-likelihood + gradient evaluation (min of {args.repeats}, "
            f"{args.blas_threads} BLAS thread(s)) =="
        )
        with threadpool_limits(limits=args.blas_threads, user_api="blas"):
            likelihood_timings(args.sizes, repeats=args.repeats)
    if everything or args.parallel:
        print("\n== parallel candidates vs threaded BLAS ==")
        parallel_timing()
    if everything or args.methods:
        if args.train and args.val:
            X, y, Xv, yv, features = load_split(args.train, args.val, args.target)
            print(f"\n== methods on {args.train}: {len(y)} train rows, {len(features)} inputs ==")
        else:
            X, y, Xv, yv = synthetic_study()
            print(f"\n== methods on synthetic data: {len(y)} train rows, {X.shape[1]} inputs ==")
        with threadpool_limits(limits=2, user_api="blas"):
            method_timings(X, y, Xv, yv, args.only)
    if everything or args.recovery:
        print(f"\n== structure recovery over {args.seeds} seeds ==")
        recovery_rates(args.seeds)
    print(_load())


if __name__ == "__main__":
    main()
