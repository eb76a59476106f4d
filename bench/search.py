"""Benchmarks of the kernel search: ``python -m bench.search``.

Parts (all by default, or pick with flags):

``--likelihood``  one log-likelihood + gradient evaluation, ours vs sklearn vs one
                  Cholesky of the same matrix and vs the floor of any exact gradient
                  (the factorisation and the inverse), n = 500, 1000, 2000 (``--sizes``);
``--parallel``    a batch of candidate fits: two workers × one BLAS thread vs one
                  process × two BLAS threads;
``--methods``     wall time of every method with its default settings on the default
                  study (``--train``/``--val`` Parquet files and ``--target``, or
                  synthetic data of that size);
``--recovery``    structure-recovery rates over ``--seeds`` seeds.

The recovery benchmark (``--benchmark``, not part of the default run): every method of
:data:`RECOVERY_METHODS` on every case of
:data:`bench.synthetic.BENCHMARK_CASES` over ``--seeds`` draws of ``--n`` points
(``--only``/``--cases`` pick), rows to ``--out``; it prints the per-case summary and the
per-method table of draws recovered as identifiability allows
(:func:`recovery_table`); ``--table ROWS.csv ...`` prints both from written rows.

Comparisons with the plain SE-ARD GP (not part of the default run):
``--ard-comparison SPLIT_DIR FEATURES_JSON`` runs a search and compares exact
600-row fits; ``--pipeline-comparison results/<study>/<dataset>/repeat_<r> ...`` refits a
finished pipeline's final model of ``--method`` and its SE-ARD peer as the
evaluation stage does and scores both on the validation and test splits;
``--structure-panel results/<study>/<dataset>/repeat_<r> ...`` fits hand-written structures
(:data:`PANEL_STRUCTURES`) as that peer is fitted and compares each with it.

Timings are the minimum over ``--repeats`` runs; the load average is printed
because other jobs on the machine inflate every figure.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import time

import numpy as np
import pandas as pd
from scipy.linalg import cholesky, lapack
from sklearn.gaussian_process import GaussianProcessRegressor
from threadpoolctl import threadpool_info, threadpool_limits

from wheelgp.contract import RUN_ID
from wheelgp.gp import FastGaussianProcessRegressor
from wheelgp.kernels import KernelExpr, parse_kernel

BENCH_KERNELS = [
    "Constant * RBF + White",
    "Constant * RBF(ard) + White",
    "Constant * Matern52(ard) + White",
    "Constant * RBF(d0) * Periodic(d1) + Constant * DotProduct(d2) + White",
    # what the compositional search emits at depths 2 to 4 on the default study's inputs
    "Constant * Matern52(ard) * RBF(ard) + White",
    "Constant * Matern52(ard) * Periodic(d0) + Constant * RationalQuadratic(d1) + White",
    "Constant * Matern52(ard) * RBF(d0) + Constant * Periodic(d1) * DotProduct(d2) + White",
    "Constant * RBF(ard) + Constant * Matern52(ard) + Constant * RBF(ard) * Periodic(d0) + White",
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
    """DataFrame: n, kernel, k, seconds for ours / sklearn / one Cholesky, and ratios.

    ``floor_ms`` is what every exact gradient pays before any kernel arithmetic: the
    Cholesky factorisation and the inverse from it (LAPACK ``potrf`` + ``potri``, about
    three factorisations' flops), so ``ours/chol`` cannot go below ``floor/chol``.
    """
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
            t_floor = _best_of(lambda K=K: _factor_and_invert(K), repeats)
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
                    "floor_ms": 1e3 * t_floor,
                    "ours_ms": 1e3 * t_fast,
                    "sklearn_ms": 1e3 * t_ref,
                    "floor/chol": t_floor / t_chol,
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


def _factor_and_invert(K):
    c, _ = lapack.dpotrf(K, lower=1, clean=0, overwrite_a=0)
    return lapack.dpotri(c, lower=1, overwrite_c=1)


def _fmt_row(r):
    return (
        f"n={r['n']:5d} k={r['k']:2d} chol {r['cholesky_ms']:7.1f} ms"
        f" (floor {r['floor/chol']:3.1f}x) | ours {r['ours_ms']:7.1f} ms"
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
    from bench.synthetic import recovered, sample_case
    from wheelgp.search import search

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


#: Methods the recovery benchmark compares: (label, method, settings). Every method of
#: :data:`wheelgp.search.METHODS` with its library defaults (the thesis's halving, PC
#: comparison and greedy BIC search only their own spaces: sums of base kernels on all
#: inputs, or one kernel), and the compositional search as it was before the beam.
RECOVERY_METHODS = [
    ("compositional", "compositional", {}),
    # the compositional search cut down to CKS's three bases, one path and depth 3
    (
        "compositional_cks3",
        "compositional",
        {
            "beam": 1,
            "max_depth": 3,
            "base_kernels": ["RBF", "Periodic", "DotProduct"],
            "ard_bases": [],
            "all_input_bases": [],
            "restarts": 0,
            "data_starts": False,
            "data_fresh_start": False,
        },
    ),
    ("greedy_bic", "greedy_bic", {}),
    ("forward_bic", "forward_bic", {}),
    ("halving", "halving", {}),
    ("pc_compare", "pc_compare", {}),
    ("greedy_aic", "greedy_aic", {}),
    ("subset_bic", "subset_bic", {}),
]

#: Nats per held-out point within which a found kernel predicts as well as the truth.
RECOVERY_TOLERANCE = 0.02


def recovered_as_identifiable(rows: pd.DataFrame, tolerance: float = RECOVERY_TOLERANCE):
    """Per benchmark row: recovered as the draw allows (a boolean Series).

    A draw is recovered when the found structure is the truth's canonical form
    (``recovered``: :func:`bench.synthetic.recovered`), or when the found
    kernel's held-out log likelihood per point is within ``tolerance`` nats of the
    truth's, fitted the same way on the same rows (:func:`fit_truth`): on a draw of
    this size the data cannot tell the two apart, so no criterion could be asked to.
    """
    gap = rows["true_heldout_ll"] - rows["heldout_ll"]
    return rows["recovered"].astype(bool) | (gap <= tolerance)


def _predictive(expr, X, y, X_new, alpha):
    """Mean and std (noise included) of a GP with ``expr``'s values, conditioned on (X, y)."""
    gpr = FastGaussianProcessRegressor(
        expr.to_sklearn(X.shape[1]), alpha=alpha, normalize_y=True, optimizer=None
    )
    gpr.fit(X, y)
    return gpr.predict(X_new, return_std=True)


def _scores(expr, alpha, s, Xs):
    mean, std = _predictive(expr, Xs["train"], s["y_train"], Xs["held"], alpha)
    from wheelgp.evaluate.metrics import log_predictive_density, rmse

    loglik = log_predictive_density(s["y_held"], mean, np.maximum(std, 1e-12))
    extra, _ = _predictive(expr, Xs["train"], s["y_train"], Xs["extra"], alpha)
    return float(loglik.mean()), rmse(s["y_extra"], extra)


def fit_truth(truth, X, y, X_val, y_val, seed, restarts=3):
    """The generating structure fitted by ML-II as a search fits a candidate: the same
    jitter ladder and normalisation, from its defaults, data-driven values (and, with a
    Periodic, twice the periodogram's period) and ``restarts`` random draws."""
    from wheelgp.search.candidates import fit_candidate
    from wheelgp.search.settings import COMMON_SETTINGS
    from wheelgp.search.starts import data_driven_theta, subharmonic_theta

    expr = truth.unfitted().canonical()
    centred = y - y.mean()
    starts = [data_driven_theta(expr, X, centred, y), subharmonic_theta(expr, X, centred, y)]
    return fit_candidate(
        expr,
        X,
        y,
        X_val,
        y_val,
        restarts=restarts,
        seed=seed,
        max_iter=COMMON_SETTINGS["max_iter"],
        jitter=COMMON_SETTINGS["jitter"],
        blas_threads=1,
        starts=[t for t in starts if t is not None],
    )


def recovery_benchmark(
    seeds=10, cases=None, methods=None, n=200, log=print, overrides=None, out=None
):
    """Per case, seed and method: recovered?, held-out log likelihood and extrapolation RMSE.

    Data: :func:`bench.synthetic.sample_benchmark_case` (``n`` points). The
    found kernel (as its search fitted it) and the generating structure (fitted by
    :func:`fit_truth`) condition on the same training rows in the same standardised
    units; the held-out log likelihood is the mean log predictive density of the
    held-out rows (nats per point), the extrapolation RMSE that of the 10 % of rows
    beyond the training range in input 0. Seeds are the outer loop (every case gets
    its first seeds first); ``overrides`` update every method's settings; ``out``
    (a CSV path) receives the rows so far after each search.
    """
    from bench.synthetic import BENCHMARK_CASES, recovered, sample_benchmark_case
    from wheelgp.search import search, transform_inputs

    rows = []
    for seed in range(seeds):
        for case in cases or list(BENCHMARK_CASES):
            s = sample_benchmark_case(case, n, seed)
            truth = s["truth"].unfitted()
            # the truth fitted on each method's input units (the same for every
            # method that standardises on all training rows)
            truth_fits = {}
            for label, method, settings in RECOVERY_METHODS:
                if methods and label not in methods:
                    continue
                t0 = time.perf_counter()
                settings = {**settings, **(overrides or {})}
                result = search(
                    method, s["X_train"], s["y_train"], s["X_val"], s["y_val"], settings, seed
                )
                seconds = time.perf_counter() - t0
                Xs = {k: transform_inputs(s[f"X_{k}"], result) for k in BENCH_SPLITS}
                units = Xs["train"].tobytes()
                if units not in truth_fits:
                    fit = fit_truth(truth, Xs["train"], s["y_train"], Xs["val"], s["y_val"], seed)
                    truth_fits[units] = fit, _scores(fit.expr, fit.row["alpha"], s, Xs)
                fit, truth_scores = truth_fits[units]
                chosen = result.trace.loc[result.info["chosen_candidate"]]
                found = _scores(result.kernel, float(chosen["alpha"]), s, Xs)
                d = s["X_train"].shape[1]
                tried = [
                    recovered(KernelExpr.from_json(json.loads(j)), s["truth"], d)
                    for j in result.trace["kernel_json"]
                    if isinstance(j, str) and j
                ]
                rows.append(
                    {
                        "case": case,
                        "seed": seed,
                        "method": label,
                        # the generating kernel with its values: an input it ignores
                        # (length scale at the bound) is not part of its structure
                        "recovered": bool(recovered(result.kernel, s["truth"], d)),
                        "found": str(result.kernel.unfitted()),
                        # the fitted kernel (values: the equivalence rules read length scales)
                        "found_json": json.dumps(result.kernel.to_json()),
                        # where a miss comes from: the truth never fitted, or fitted
                        # and rejected by the criterion (BIC of both on the same rows)
                        "truth_tried": bool(any(tried)),
                        "found_bic": float(chosen["bic"]),
                        "true_bic": float(fit.row["bic"]),
                        "heldout_ll": found[0],
                        "true_heldout_ll": truth_scores[0],
                        "extrap_rmse": found[1],
                        "true_extrap_rmse": truth_scores[1],
                        "candidates": int(result.info["n_candidates"]),
                        "seconds": seconds,
                    }
                )
                r = rows[-1]
                if out:
                    pd.DataFrame(rows).to_csv(out, index=False)
                log(
                    f"{case:26s} seed {seed} {label:18s} rec={int(r['recovered'])} "
                    f"ll {r['heldout_ll']:.3f} (true {r['true_heldout_ll']:.3f}) "
                    f"extrap {r['extrap_rmse']:.3f} (true {r['true_extrap_rmse']:.3f}) "
                    f"{seconds:.0f} s  {r['found']}"
                )
    return pd.DataFrame(rows)


BENCH_SPLITS = ("train", "val", "held", "extra")


def recovery_table(df: pd.DataFrame, tolerance: float = RECOVERY_TOLERANCE) -> pd.DataFrame:
    """Per method (rows) and case (columns): draws recovered as identifiability allows
    (:func:`recovered_as_identifiable`) out of the draws run, e.g. ``9/10``.

    Columns: ``method``, one per case in benchmark order, ``all`` (over every
    case), ``structure`` (draws whose found structure is the truth's canonical
    form, over every case) and ``cases_9_of_10`` (cases with at least 90 % of
    their draws recovered). Methods in :data:`RECOVERY_METHODS` order.
    """
    df = df.assign(identifiable=recovered_as_identifiable(df, tolerance))
    cases = list(dict.fromkeys(df["case"]))
    labels = [m for m, _, _ in RECOVERY_METHODS if m in set(df["method"])]
    labels += [m for m in dict.fromkeys(df["method"]) if m not in labels]
    out = []
    for method in labels:
        g = df[df["method"] == method]
        row = {"method": method}
        enough = 0
        for case in cases:
            c = g[g["case"] == case]
            row[case] = f"{int(c['identifiable'].sum())}/{len(c)}" if len(c) else ""
            enough += bool(len(c)) and c["identifiable"].mean() >= 0.9
        row["all"] = f"{int(g['identifiable'].sum())}/{len(g)}"
        row["structure"] = f"{int(g['recovered'].sum())}/{len(g)}"
        row["cases_9_of_10"] = f"{enough}/{g['case'].nunique()}"
        out.append(row)
    return pd.DataFrame(out)


def recovery_summary(df: pd.DataFrame) -> pd.DataFrame:
    """Per case and method: recovered seeds, and for the others the held-out log
    likelihood gap to the truth (worst seed, nats/point; positive: found is worse)
    and how many of them fitted the truth and found it worse by BIC."""
    df = df.assign(ll_gap=df["true_heldout_ll"] - df["heldout_ll"])
    out = []
    for (case, method), g in df.groupby(["case", "method"], sort=False):
        missed = g[~g["recovered"]]
        out.append(
            {
                "case": case,
                "method": method,
                "recovered": f"{int(g['recovered'].sum())}/{len(g)}",
                "within_0.02": int(recovered_as_identifiable(g).sum()),
                "worst_ll_gap_missed": float(missed["ll_gap"].max()) if len(missed) else 0.0,
                # misses where the truth was fitted and has the worse BIC: the criterion's
                "missed_truth_worse_bic": (
                    int((missed["truth_tried"] & (missed["true_bic"] > missed["found_bic"])).sum())
                    if "true_bic" in g
                    else np.nan
                ),
                "heldout_ll": float(g["heldout_ll"].mean()),
                "true_heldout_ll": float(g["true_heldout_ll"].mean()),
                "extrap_rmse": float(g["extrap_rmse"].mean()),
                "true_extrap_rmse": float(g["true_extrap_rmse"].mean()),
                "seconds": float(g["seconds"].mean()),
            }
        )
    return pd.DataFrame(out)


def ard_comparison(
    split_dir, features_json, method="compositional", settings=None, seed=0, result=None
):
    """The searched kernel against a plain ``C·RBF(ARD) + White`` GP on a study's splits.

    Both are fitted by the evaluation protocol (:func:`wheelgp.gp.fit.fit_gp`:
    ML-II on the same seeded ``train_subsample`` training rows, standard scaling;
    the found kernel starts from its searched values) and scored on the validation
    and test splits. Returns one row per split with both models' RMSE/NLPD and the
    paired difference (found − ARD) with its by-run bootstrap interval. ``result``:
    a search already run on these splits (else ``method`` runs here).
    """
    from wheelgp.evaluate.models import basic_kernel
    from wheelgp.evaluate.settings import DEFAULT_EVALUATION_SETTINGS as EVAL_DEFAULTS
    from wheelgp.gp.fit import fit_gp, subsample_rows
    from wheelgp.io import read_json
    from wheelgp.search import search

    chosen = read_json(features_json)
    features, target = chosen["features"], chosen["target"]
    frames = {
        s: pd.read_parquet(f"{split_dir}/{s}.parquet") for s in ("train", "validation", "test")
    }
    X = {s: f[features].to_numpy(float) for s, f in frames.items()}
    y = {s: f[target].to_numpy(float) for s, f in frames.items()}
    t0 = time.perf_counter()
    if result is None:
        result = search(
            method, X["train"], y["train"], X["validation"], y["validation"], settings, seed
        )
    search_seconds = time.perf_counter() - t0
    rows = subsample_rows(len(y["train"]), EVAL_DEFAULTS["train_subsample"], seed)
    models = {
        "found": fit_gp(result.kernel, X["train"][rows], y["train"][rows], random_state=seed),
        "ard": fit_gp(
            basic_kernel(len(features), ard=True),
            X["train"][rows],
            y["train"][rows],
            random_state=seed,
        ),
    }
    about = {"kernel": str(result.kernel), "search_seconds": search_seconds}
    return _paired_splits(models, X, y, frames, about, seed)


def _paired_splits(models, X, y, frames, about, seed, chunk=2000):
    """Validation and test scores of two fitted GPs (``models``: a first, b second) and
    their paired difference a − b with its by-run bootstrap interval; one row per split."""
    from wheelgp.evaluate.intervals import RunBootstrap
    from wheelgp.evaluate.metrics import nlpd, rmse
    from wheelgp.gp.fit import predict_gp

    (a, _), (b, _) = models.items()
    out = []
    for split in ("validation", "test"):
        pred = {m: predict_gp(fit, X[split], chunk) for m, fit in models.items()}
        boot = RunBootstrap(y[split], frames[split]["run_id"].to_numpy(), seed=seed)
        for m, (mean, std) in pred.items():
            boot.add(m, mean, std)
        diff = boot.difference(a, b).set_index("metric")
        row = {"split": split, **about}
        for m, (mean, std) in pred.items():
            row[f"{m}_rmse"] = rmse(y[split], mean)
            row[f"{m}_nlpd"] = nlpd(y[split], mean, std)
        for metric in ("rmse", "nlpd"):
            d, low, high = diff.loc[metric, ["value", "low", "high"]]
            row[f"d_{metric}"], row[f"d_{metric}_low"], row[f"d_{metric}_high"] = d, low, high
        out.append(row)
    return pd.DataFrame(out)


def _repeat_splits(repeat_dir):
    """``features, target, frames, X, y`` of a finished study's result folder
    ``results/<study>/<dataset>/repeat_<r>``: its chosen inputs, and its train, validation
    and test splits as tables and arrays."""
    from wheelgp.evaluate.models import design_matrix
    from wheelgp.io import read_json

    chosen = read_json(f"{repeat_dir}/features/features.json")
    features, target = chosen["features"], chosen["target"]
    splits = ("train", "validation", "test")
    frames = {s: pd.read_parquet(f"{repeat_dir}/split/{s}.parquet") for s in splits}
    X, y = {}, {}
    for s in splits:
        X[s], y[s] = design_matrix(frames[s], features, target, s)
    return features, target, frames, X, y


def _se_ard_peer(frames, X, y, settings, seed):
    """The evaluation's deployed SE-ARD peer on one repeat's splits
    (:func:`~wheelgp.evaluate.peers.fit_se_ard_peer`, its GP rows and runs as there)."""
    from wheelgp.evaluate.peers import fit_se_ard_peer
    from wheelgp.gp.fit import subsample_rows
    from wheelgp.gp.runs import RowRuns

    rows = subsample_rows(len(y["train"]), settings["train_subsample"], seed)
    peer = fit_se_ard_peer(
        X["train"],
        y["train"],
        X["validation"],
        y["validation"],
        rows,
        settings,
        seed,
        RowRuns.from_frame(frames["train"]),
        validation_runs=frames["validation"][RUN_ID].to_numpy(),
    )
    return peer["se_ard"]


def pipeline_comparison(repeat_dir, method="compositional", evaluation=None, seed=0):
    """A method's final model against the SE-ARD peer, as the pipeline fits them, on the
    validation and the test split.

    ``repeat_dir`` is a pipeline result, ``results/<study>/<dataset>/repeat_<r>``: its split,
    its ``features/features.json`` and the search's ``search/<method>/kernel.json``.
    Both models are refitted exactly as the evaluation stage fits them
    (:func:`wheelgp.evaluate.evaluate.fit_method_models`, and the peer's
    :func:`~wheelgp.evaluate.peers.fit_se_ard_peer`), sparse on every training row past
    the exact-row limit, with the ``evaluation`` settings (None: the defaults, those
    of ``config/config.yaml``); ``seed`` is ``evaluate.seed``. Every validation and
    test row is scored. The pipeline's tables score the test split; this also gives
    the validation half of "final − SE-ARD" (difference and by-run interval).
    """
    from wheelgp.evaluate.evaluate import fit_method_models
    from wheelgp.evaluate.settings import resolve_settings
    from wheelgp.io import read_json

    settings = resolve_settings(evaluation)
    features, target, frames, X, y = _repeat_splits(repeat_dir)
    kernel = read_json(f"{repeat_dir}/search/{method}/kernel.json")
    t0 = time.perf_counter()
    models, _, record = fit_method_models(
        kernel,
        frames["train"],
        frames["validation"],
        features,
        target,
        settings,
        seed,
        kernel.get("alpha"),
        kernel.get("input_transform", "standard"),
    )
    final_seconds = time.perf_counter() - t0
    peer = _se_ard_peer(frames, X, y, settings, seed)
    about = {
        "method": method,
        "kernel": kernel["expression"],
        "final_kernel": (record["final_kernel"] or {}).get("expression"),
        "final_seconds": final_seconds,
    }
    fits = {"final": models["final"], "se_ard": peer.estimator}
    return _paired_splits(fits, X, y, frames, about, seed, settings["predict_chunk"])


#: ``--structure-panel``: structures a user would write by hand instead of the plain
#: SE-ARD GP (the panel's reference: the evaluation's own ``se_ard`` peer)
PANEL_STRUCTURES = (
    "Constant * Matern52(ard) + White",
    "Constant * RationalQuadratic + White",
    "Constant * RBF(ard) + Constant * RBF(ard) + White",
    "Constant * RBF(ard) + Constant * Matern52(ard) + White",
    "Constant * RBF(ard) + Constant * DotProduct + White",
    "Constant * RBF(ard) * DotProduct + White",
)


def structure_panel(repeat_dir, structures=PANEL_STRUCTURES, evaluation=None, seed=0):
    """Hand-written structures, each fitted as the pipeline deploys a GP, against SE-ARD.

    Is there structure to find under this deployment? The reference is the
    evaluation's SE-ARD peer (:func:`wheelgp.evaluate.peers.fit_se_ard_peer`); each
    of ``structures`` is fitted by the same protocol (ML-II with
    ``peers.se_ard_restarts`` restarts on the seeded ``train_subsample`` training
    rows, standard scaling) and deployed the same way
    (:class:`~wheelgp.evaluate.evaluate.Deployment`: its sparse refit on every
    training row past the exact-row limit, with the sparse option and the
    validation variance chosen on the validation runs as the peer's are,
    :func:`~wheelgp.evaluate.evaluate.choose_sparse` and
    :func:`~wheelgp.evaluate.models.with_validation_variance`). Each is scored on
    the validation and test splits of ``repeat_dir``
    (``results/<study>/<dataset>/repeat_<r>``) against the peer
    (:func:`_paired_splits`: ``model_*`` − ``se_ard_*`` with its by-run interval).
    Returns one row per structure and split.
    """
    from wheelgp.evaluate.evaluate import Deployment, choose_sparse
    from wheelgp.evaluate.models import with_validation_variance
    from wheelgp.evaluate.settings import resolve_settings
    from wheelgp.gp.fit import fit_gp, subsample_rows
    from wheelgp.gp.runs import RowRuns, take_rows

    settings = resolve_settings(evaluation)
    features, _, frames, X, y = _repeat_splits(repeat_dir)
    rows = subsample_rows(len(y["train"]), settings["train_subsample"], seed)
    runs = RowRuns.from_frame(frames["train"])
    peer = _se_ard_peer(frames, X, y, settings, seed).estimator
    deploy = Deployment(X["train"], y["train"], settings, seed, runs)
    validation_runs = frames["validation"][RUN_ID].to_numpy()
    gp_runs = take_rows(runs, rows)
    out = []
    for text in structures:
        t0 = time.perf_counter()
        kernel = parse_kernel(text).to_sklearn(len(features))
        # the peer's fit options: the protocol and its restarts
        fit = fit_gp(kernel, X["train"][rows], y["train"][rows], peer.config, seed, runs=gp_runs)
        model, _ = choose_sparse(
            fit,
            deploy(fit),
            X["train"],
            y["train"],
            X["validation"],
            y["validation"],
            settings,
            seed,
            runs,
            validation_runs,
        )
        model = with_validation_variance(model, X["validation"], y["validation"], settings)
        about = {"structure": text, "kind": model.kind, "status": model.status}
        about["fit_seconds"] = time.perf_counter() - t0
        fits = {"model": model, "se_ard": peer}
        out.append(_paired_splits(fits, X, y, frames, about, seed, settings["predict_chunk"]))
    return pd.concat(out, ignore_index=True)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m bench.search", description=__doc__)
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
    parser.add_argument(
        "--only",
        nargs="+",
        help="methods to time, or the recovery benchmark's methods (labels of "
        "RECOVERY_METHODS; default: all)",
    )
    parser.add_argument("--benchmark", action="store_true", help="the recovery benchmark")
    parser.add_argument("--cases", nargs="+", help="recovery benchmark cases (default: all)")
    parser.add_argument("--n", type=int, default=200, help="points per recovery draw")
    parser.add_argument("--out", help="CSV of the recovery benchmark's rows")
    parser.add_argument(
        "--table",
        nargs="+",
        metavar="CSV",
        help="print the recovery tables of benchmark rows written by --out (several files: "
        "their rows together)",
    )
    parser.add_argument(
        "--ard-comparison",
        nargs=2,
        metavar=("SPLIT_DIR", "FEATURES_JSON"),
        help="searched kernel vs a plain C·RBF(ARD)+White GP on a study's splits",
    )
    parser.add_argument(
        "--pipeline-comparison",
        nargs="+",
        metavar="REPEAT_DIR",
        help="a method's final model vs the SE-ARD peer as the pipeline fits them, on the "
        "validation and test splits of results/<study>/<dataset>/repeat_<r> (one or more)",
    )
    parser.add_argument(
        "--structure-panel",
        nargs="+",
        metavar="REPEAT_DIR",
        help="hand-written structures (PANEL_STRUCTURES) fitted and deployed as the SE-ARD "
        "peer is, each against the peer, on the validation and test splits of "
        "results/<study>/<dataset>/repeat_<r> (one or more)",
    )
    parser.add_argument("--method", default="compositional")
    return parser


def main(argv=None):
    args = _parser().parse_args(argv)
    if args.table:
        df = pd.concat([pd.read_csv(p) for p in args.table], ignore_index=True)
        print(recovery_summary(df).to_string(index=False, float_format=lambda v: f"{v:.3f}"))
        print(recovery_table(df).to_string(index=False))
        return
    if args.structure_panel or args.pipeline_comparison:
        if args.structure_panel:
            dirs, score = args.structure_panel, structure_panel
        else:
            dirs = args.pipeline_comparison
            score = functools.partial(pipeline_comparison, method=args.method)
        with threadpool_limits(limits=2, user_api="blas"):
            df = pd.concat([score(d).assign(repeat_dir=d) for d in dirs], ignore_index=True)
        print(df.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
        if args.out:
            df.to_csv(args.out, index=False)
        return
    if args.ard_comparison:
        with threadpool_limits(limits=2, user_api="blas"):
            df = ard_comparison(*args.ard_comparison, method=args.method)
        print(df.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
        return
    if args.benchmark:
        with threadpool_limits(limits=1, user_api="blas"):
            df = recovery_benchmark(args.seeds, args.cases, args.only, args.n, out=args.out)
        print(recovery_summary(df).to_string(index=False, float_format=lambda v: f"{v:.3f}"))
        print(
            f"\nRecovered (the truth's canonical form, or within {RECOVERY_TOLERANCE} nats per"
            " held-out point of the truth's fit), per method and case:"
        )
        print(recovery_table(df).to_string(index=False))
        return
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
