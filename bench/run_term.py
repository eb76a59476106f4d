"""The run term against white noise: the fit's learning curve on one split repeat.

For each residual model (``white``, ``run``) and each number of training rows
used for the hyperparameters, the plain SE-ARD GP (the evaluation's peer
kernel, ``C * RBF(ARD) + White``, standard scaling) is fitted exactly on that
many seeded training rows; past ``--exact-limit`` rows it is the sparse GP on
every training row started from the exact fit on ``--start`` rows, with
``--sparse-iter`` iterations of the sparse bound (the block-noise bound for
``run``). Each fit is scored on the validation and test runs with by-run
95 % intervals; the fitted white-noise level and run term are printed beside.

``--deploy`` also scores each exact fit as the studies deploy it: the sparse
GP on every training row with the fit's hyperparameters (no iterations), its
posterior ``white`` for a white-noise fit, and for a run-aware one both
``block`` (the block-noise posterior) and ``equiv`` (a white posterior whose
noise is the white noise plus the term's new-run variance, the rows of a run
weighted as if independent). Every row after the first of its noise model
also gets its paired difference to that first row (``d_<split>_<metric>``,
RMSE and NLPD, by-run 95 % interval): whether more rows for the
hyperparameters make the fit better or worse. ``--drop`` leaves input columns
out of the features (e.g. ``coordinate_x``, a clock within a run).
``--inducing`` gives the sparse GPs' numbers of inducing inputs (each sparse
point is fitted with every one; the studies use 256) and
``--optimize-inducing`` optimises the inducing inputs with the hyperparameters
when there are iterations.

    python -m bench.run_term results/default/scm/repeat_0 --rows 600,1500,all --sparse-iter 0,10
    python -m bench.run_term results/default/terra/repeat_0 --rows 600,2000 --deploy \
        --drop coordinate_x
    python -m bench.run_term results/thesis/scm/repeat_0 --rows all --sparse-iter 0 \
        --noise white --inducing 256,512,1024
"""

from __future__ import annotations

import argparse
import copy
import json
import time
from dataclasses import replace

import pandas as pd

from wheelgp.evaluate.intervals import RunBootstrap
from wheelgp.evaluate.models import basic_kernel, design_matrix
from wheelgp.gp.fit import FitConfig, fit_gp, fit_sparse, predict_gp, subsample_rows
from wheelgp.gp.runs import NOISE_MODELS, RowRuns

SPARSE = {"inducing": 256, "init": "greedy_variance", "optimize_inducing": False, "jitter": 1e-6}


def _splits(repeat_dir):
    with open(f"{repeat_dir}/features/features.json") as handle:
        chosen = json.load(handle)
    frames = {
        s: pd.read_parquet(f"{repeat_dir}/split/{s}.parquet")
        for s in ("train", "validation", "test")
    }
    return chosen["features"], chosen["target"], frames


def _scores(model, name, inputs, boots, out):
    """Score ``model`` on the validation and test runs (``inputs``: their design
    matrices) into ``out``, and add its predictions to ``boots`` (one
    :class:`RunBootstrap` per split) as ``name``."""
    for split, X in inputs.items():
        mean, std = predict_gp(model, X)
        table = boots[split].add(name, mean, std).intervals(name).set_index("metric")
        for metric in ("rmse", "nlpd", "coverage95", "r2"):
            if metric in table.index:
                out[f"{split}_{metric}"] = float(table.loc[metric, "value"])
                out[f"{split}_{metric}_low"] = float(table.loc[metric, "low"])
                out[f"{split}_{metric}_high"] = float(table.loc[metric, "high"])
    return out


def _against_first(table: pd.DataFrame, boots) -> pd.DataFrame:
    """Each row's paired difference (row − the first scored row of its noise model, the
    fewest rows) in RMSE and NLPD on both splits, with the by-run 95 % interval:
    ``d_<split>_<metric>`` and its ``_low``/``_high``; NaN for the first row itself."""
    scored = table[table["status"] == "ok"]
    for _, group in scored.groupby("noise", sort=False):
        first = str(group.index[0])
        for index in group.index[1:]:
            for split in ("validation", "test"):
                diff = boots[split].difference(str(index), first).set_index("metric")
                for metric in ("rmse", "nlpd"):
                    column = f"d_{split}_{metric}"
                    table.loc[index, column] = float(diff.loc[metric, "value"])
                    table.loc[index, f"{column}_low"] = float(diff.loc[metric, "low"])
                    table.loc[index, f"{column}_high"] = float(diff.loc[metric, "high"])
    return table


def run_term_curve(
    repeat_dir,
    rows=(600, 1500),
    sparse_iter=(0,),
    noises=NOISE_MODELS,
    start=600,
    exact_limit=2000,
    seed=0,
    log=print,
    deploy=False,
    drop=(),
    inducing=(SPARSE["inducing"],),
    optimize_inducing=False,
) -> pd.DataFrame:
    """One row per (noise, rows, sparse iterations and inducing inputs, or deployment):
    fitted noise levels and scores (the other arguments as the command's options)."""
    features, target, frames = _splits(repeat_dir)
    unknown = sorted(set(drop) - set(features))
    if unknown:
        raise SystemExit(f"bench.run_term: --drop {unknown}: not among the features {features}")
    features = [f for f in features if f not in drop]
    X, y = design_matrix(frames["train"], features, target, "train")
    runs = RowRuns.from_frame(frames["train"])
    scored = {s: design_matrix(frames[s], features, target, s) for s in ("validation", "test")}
    inputs = {split: X_split for split, (X_split, _) in scored.items()}
    boots = {
        split: RunBootstrap(y_split, frames[split]["run_id"].to_numpy())
        for split, (_, y_split) in scored.items()
    }
    out = []
    for noise in noises:
        config = FitConfig(noise=noise)
        exact_fits = {}

        def exact(n, config=config, exact_fits=exact_fits):
            if n not in exact_fits:
                picked = subsample_rows(len(y), n, seed)
                t0 = time.perf_counter()
                kernel = basic_kernel(X.shape[1], ard=True)
                fit = fit_gp(kernel, X[picked], y[picked], config, seed, runs=runs.take(picked))
                exact_fits[n] = (fit, time.perf_counter() - t0)
            return exact_fits[n]

        for n in rows:
            n = len(y) if n in (None, "all") else min(int(n), len(y))
            points = (
                [(n, None, None)]
                if n <= exact_limit
                else [(n, it, m) for it in sparse_iter for m in inducing]
            )
            for size, iterations, m in points:
                if iterations is None:
                    model, seconds = exact(size)
                else:
                    begin, begin_seconds = exact(start)
                    t0 = time.perf_counter()
                    settings = {
                        **SPARSE,
                        "inducing": int(m),
                        "optimize_inducing": bool(optimize_inducing and iterations),
                        "max_iter": iterations,
                    }
                    model = fit_sparse(
                        begin.kernel_,
                        X,
                        y,
                        config,
                        settings,
                        seed,
                        copy.deepcopy(begin.pipeline[0]),
                        runs=runs,
                        run_term=begin.run_term_,
                    )
                    seconds = begin_seconds + time.perf_counter() - t0
                fits = [(model, iterations, m, None, seconds)]
                if deploy and iterations is None and model.ok:
                    deployed_fits = _deployed(model, X, y, runs, seed, inducing[0])
                    fits += [
                        (deployed, 0, inducing[0], mode, seconds + extra)
                        for mode, (deployed, extra) in deployed_fits.items()
                    ]
                for fitted, its, m_used, mode, secs in fits:
                    row = {
                        "noise": noise,
                        "rows": size,
                        "kind": fitted.kind,
                        "sparse_iter": its,
                        "inducing": m_used,
                        "deploy": mode,
                        "status": fitted.status,
                        "seconds": secs,
                    }
                    if fitted.ok:
                        row["white_noise"] = float(fitted.kernel_.k2.noise_level)
                        term = fitted.run_term_
                        terms = term.to_dict() if term else {}
                        row.update({f"run_{k}": v for k, v in terms.items()})
                        _scores(fitted, str(len(out)), inputs, boots, row)
                    log(json.dumps(row))
                    out.append(row)
    return _against_first(pd.DataFrame(out), boots)


def _deployed(exact, X, y, runs, seed, inducing=SPARSE["inducing"]) -> dict:
    """``mode -> (sparse GP on every row with the exact fit's hyperparameters, seconds)``:
    ``white`` for a white-noise fit; ``block`` and ``equiv`` for a run-aware one."""
    settings = {**SPARSE, "inducing": int(inducing), "max_iter": 0}
    term = exact.run_term_
    out = {}
    for mode in ("white",) if term is None else ("block", "equiv"):
        kernel, config, options = exact.kernel_, exact.config, {}
        if mode == "block":
            options = {"runs": runs, "run_term": term}
        else:
            config = replace(config, noise="white")
            if mode == "equiv":
                kernel = kernel.clone_with_theta(kernel.theta)
                kernel.k2.noise_level = kernel.k2.noise_level + term.new_run_variance
        t0 = time.perf_counter()
        scaler = copy.deepcopy(exact.pipeline[0])
        model = fit_sparse(kernel, X, y, config, settings, seed, scaler, **options)
        out[mode] = (model, time.perf_counter() - t0)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m bench.run_term", description=__doc__)
    parser.add_argument("repeat_dir")
    parser.add_argument("--rows", default="600,1500,all")
    parser.add_argument("--sparse-iter", default="0,10")
    parser.add_argument("--noise", default=",".join(NOISE_MODELS))
    parser.add_argument(
        "--deploy", action="store_true", help="also score each exact fit deployed as sparse"
    )
    parser.add_argument("--drop", default="", help="comma-separated input columns to leave out")
    parser.add_argument(
        "--inducing",
        default=str(SPARSE["inducing"]),
        help="comma-separated numbers of inducing inputs",
    )
    parser.add_argument(
        "--optimize-inducing", action="store_true", help="optimise the inducing inputs too"
    )
    parser.add_argument("--out", default=None, help="write the table as CSV here")
    args = parser.parse_args(argv)
    rows = [r if r == "all" else int(r) for r in args.rows.split(",")]
    iters = [int(v) for v in args.sparse_iter.split(",")]
    drop = [c for c in args.drop.split(",") if c]
    table = run_term_curve(
        args.repeat_dir,
        rows,
        iters,
        args.noise.split(","),
        deploy=args.deploy,
        drop=drop,
        inducing=[int(m) for m in args.inducing.split(",")],
        optimize_inducing=args.optimize_inducing,
    )
    if args.out:
        table.to_csv(args.out, index=False)
    print(table.to_string(index=False))


if __name__ == "__main__":
    main()
