"""Time the evaluation stage on default-study-like data: ``python -m bench.evaluate``.

Simulates the default study's datasets (TerRA-like 200 runs, SCM-like 80
runs; no height maps), keeps the features the default config keeps, splits
70/20/10 by run, and for each kernel hands it over as the search would
(fitted on the same seeded training subsample), then times
``evaluate_peers``, ``evaluate_method`` and ``learning_curve`` with the
default settings. Run it with one BLAS/OpenMP thread, as the pipeline's jobs
run: ``OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python -m bench.evaluate``.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
import pandas as pd

DEFAULT_KERNELS = (
    "DotProduct + White",
    "Constant * RBF(ard) + DotProduct + White",
    "Constant * RBF(ard) + Constant * Matern32(ard) + DotProduct + White",
    "Constant * RBF(d1) * Periodic(d0) + Constant * Matern52(d3) + White",
)
LEAK_COLUMNS = ["force_y", "force_z", "torque_x", "torque_y", "torque_z"]


def study_splits(fidelity: str, runs: int, seed: int = 1):
    """Train/validation/test frames and feature names of a simulated dataset."""
    from wheelgp.contract import KINEMATIC_COLUMNS, RUN_ID, STEP, TARGET
    from wheelgp.features import select_features
    from wheelgp.simulate import simulate_runs
    from wheelgp.split import split_by_run

    sim = simulate_runs(fidelity=fidelity, seed=seed, n_runs=runs, height_maps=False, workers=1)
    n_runs, n_steps, _ = sim.kinematics.shape
    table = pd.DataFrame(sim.kinematics.reshape(n_runs * n_steps, -1), columns=KINEMATIC_COLUMNS)
    table.insert(0, STEP, np.tile(np.arange(n_steps), n_runs))
    table.insert(0, RUN_ID, np.repeat([f"run_{i:04d}" for i in sim.run_ids], n_steps))
    features = select_features(table, TARGET, 0.005, LEAK_COLUMNS).features
    assignment = split_by_run(table[RUN_ID], {"train": 0.7, "validation": 0.2, "test": 0.1}, 42)
    labelled = table.merge(assignment, on=RUN_ID)
    frames = [labelled[labelled["split"] == s].reset_index(drop=True) for s in SPLITS]
    return frames, features


SPLITS = ("train", "validation", "test")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--terra-runs", type=int, default=200)
    parser.add_argument("--scm-runs", type=int, default=80)
    parser.add_argument("--kernel", action="append", help="kernel string (repeatable)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")

    from wheelgp.contract import TARGET
    from wheelgp.evaluate import (
        evaluate_method,
        evaluate_peers,
        final_model_spec,
        learning_curve,
        resolve_settings,
    )
    from wheelgp.evaluate.models import design_matrix
    from wheelgp.gp.fit import fit_gp, subsample_rows
    from wheelgp.kernels import KernelExpr, parse_kernel

    settings = resolve_settings({})
    rows = []
    for fidelity, runs in (("terra", args.terra_runs), ("scm", args.scm_runs)):
        (train, validation, test), features = study_splits(fidelity, runs)
        start = time.perf_counter()
        peers, _, _ = evaluate_peers(train, validation, test, features, TARGET, settings)
        peer_seconds = time.perf_counter() - start
        hgb = peers.set_index("model").loc["hgb"]
        print(f"{fidelity}: {len(train)} train rows, features {features}")
        print(
            f"  evaluate_peers {peer_seconds:.1f} s; hgb RMSE {hgb['rmse']:.3f} "
            f"NLPD {hgb['nlpd']:.3f} coverage {hgb['coverage95']:.3f}"
        )
        X, y = design_matrix(train, features, TARGET, "train")
        subset = subsample_rows(len(y), settings["train_subsample"], 0)
        for text in args.kernel or DEFAULT_KERNELS:
            found = fit_gp(parse_kernel(text), X[subset], y[subset])  # the search's hand-over
            expr = KernelExpr.from_sklearn(found.kernel_)
            start = time.perf_counter()
            results, timings, fitted = evaluate_method(
                expr, train, validation, test, features, TARGET, settings
            )
            evaluate_seconds = time.perf_counter() - start
            kernel, options, alpha = final_model_spec(expr, fitted)
            start = time.perf_counter()
            learning_curve(kernel, train, test, features, TARGET, settings, options, 0, alpha)
            curve_seconds = time.perf_counter() - start
            by_model = results.set_index("model")
            rows.append(
                {
                    "dataset": fidelity,
                    "kernel": text,
                    "evaluate_s": round(evaluate_seconds, 1),
                    "learning_curve_s": round(curve_seconds, 1),
                    "final_tuning_s": round(
                        timings.set_index("model").loc["final", "train_seconds"], 1
                    ),
                    "basic_rmse": round(by_model.loc["basic", "rmse"], 3),
                    "final_rmse": round(by_model.loc["final", "rmse"], 3),
                    "hgb_rmse": round(hgb["rmse"], 3),
                    "final_nlpd": round(by_model.loc["final", "nlpd"], 3),
                    "final_cov95": round(by_model.loc["final", "coverage95"], 3),
                    "chosen": options.label(),
                }
            )
            print("  " + " | ".join(f"{k}={v}" for k, v in rows[-1].items() if k != "dataset"))
    print()
    print(pd.DataFrame(rows).to_string(index=False))


if __name__ == "__main__":
    main()
