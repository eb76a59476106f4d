"""The run term against white noise: the fit's learning curve on one split repeat.

For each residual model (``white``, ``run``) and each number of training rows
used for the hyperparameters, the plain SE-ARD GP (the evaluation's peer
kernel, ``C * RBF(ARD) + White``, standard scaling) is fitted exactly on that
many seeded training rows; past ``--exact-limit`` rows it is the sparse GP on
every training row started from the exact fit on ``--start`` rows, with
``--sparse-iter`` iterations of the sparse bound (the block-noise bound for
``run``). Each fit is scored on the validation and test runs with by-run
95 % intervals; the fitted white-noise level and run term are printed beside.

    python -m bench.run_term results/scm/repeat_0 --rows 600,1500,all --sparse-iter 0,10
"""

from __future__ import annotations

import argparse
import copy
import json
import time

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


def _scores(model, frames, features, target, out):
    for split in ("validation", "test"):
        X, y = design_matrix(frames[split], features, target, split)
        mean, std = predict_gp(model, X)
        boot = RunBootstrap(y, frames[split]["run_id"].to_numpy()).add("m", mean, std)
        table = boot.intervals("m").set_index("metric")
        for metric in ("rmse", "nlpd", "coverage95", "r2"):
            if metric in table.index:
                out[f"{split}_{metric}"] = float(table.loc[metric, "value"])
                out[f"{split}_{metric}_low"] = float(table.loc[metric, "low"])
                out[f"{split}_{metric}_high"] = float(table.loc[metric, "high"])
    return out


def run_term_curve(
    repeat_dir,
    rows=(600, 1500),
    sparse_iter=(0,),
    noises=NOISE_MODELS,
    start=600,
    exact_limit=2000,
    seed=0,
    log=print,
) -> pd.DataFrame:
    """One row per (noise, rows, sparse iterations): fitted noise levels and scores."""
    features, target, frames = _splits(repeat_dir)
    X, y = design_matrix(frames["train"], features, target, "train")
    runs = RowRuns.from_frame(frames["train"])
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
            points = [(n, None)] if n <= exact_limit else [(n, it) for it in sparse_iter]
            for size, iterations in points:
                if iterations is None:
                    model, seconds = exact(size)
                else:
                    begin, begin_seconds = exact(start)
                    t0 = time.perf_counter()
                    model = fit_sparse(
                        begin.kernel_,
                        X,
                        y,
                        config,
                        {**SPARSE, "max_iter": iterations},
                        seed,
                        copy.deepcopy(begin.pipeline[0]),
                        runs=runs,
                        run_term=begin.run_term_,
                    )
                    seconds = begin_seconds + time.perf_counter() - t0
                row = {
                    "noise": noise,
                    "rows": size,
                    "kind": model.kind,
                    "sparse_iter": iterations,
                    "status": model.status,
                    "seconds": seconds,
                }
                if model.ok:
                    row["white_noise"] = float(model.kernel_.k2.noise_level)
                    term = model.run_term_
                    row.update({f"run_{k}": v for k, v in (term.to_dict() if term else {}).items()})
                    _scores(model, frames, features, target, row)
                log(json.dumps(row))
                out.append(row)
    return pd.DataFrame(out)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m bench.run_term", description=__doc__)
    parser.add_argument("repeat_dir")
    parser.add_argument("--rows", default="600,1500,all")
    parser.add_argument("--sparse-iter", default="0,10")
    parser.add_argument("--noise", default=",".join(NOISE_MODELS))
    parser.add_argument("--out", default=None, help="write the table as CSV here")
    args = parser.parse_args(argv)
    rows = [r if r == "all" else int(r) for r in args.rows.split(",")]
    iters = [int(v) for v in args.sparse_iter.split(",")]
    table = run_term_curve(args.repeat_dir, rows, iters, args.noise.split(","))
    if args.out:
        table.to_csv(args.out, index=False)
    print(table.to_string(index=False))


if __name__ == "__main__":
    main()
