"""The recovery benchmark runs end to end on one small case (the full one: ``--benchmark``)."""

import json

import numpy as np

from bench.search import recovery_benchmark, recovery_summary
from bench.synthetic import BENCHMARK_CASES, benchmark_truth, sample_benchmark_case
from wheelgp.kernels import KernelExpr


def test_benchmark_has_eight_generating_structures_one_and_multi_input():
    inputs = [d for _, d in BENCHMARK_CASES.values()]
    assert len(BENCHMARK_CASES) >= 8
    assert inputs.count(1) >= 4 and sum(d > 1 for d in inputs) >= 4


def test_benchmark_draw_extrapolates_the_last_tenth_of_input_zero():
    s = sample_benchmark_case("se_d0_plus_se_d2_4d", 100, 0)
    assert len(s["X_extra"]) == 10
    assert s["X_extra"][:, 0].min() > max(s[f"X_{k}"][:, 0].max() for k in ("train", "val", "held"))
    assert len(s["X_train"]) + len(s["X_val"]) + len(s["X_held"]) == 90


def test_quick_benchmark_scores_found_and_true_kernels():
    rows = recovery_benchmark(
        seeds=1,
        cases=["se_d0_x_linear_d1_2d"],
        methods=["compositional"],
        n=60,
        log=lambda line: None,
        overrides={"n_jobs": 1, "max_candidates": 25, "max_iter": 50},
    )
    assert len(rows) == 1
    row = rows.iloc[0]
    assert row["found"] and row["candidates"] <= 25 + 3 * 2
    # the truth fitted by ML-II describes its own draw well
    assert row["true_heldout_ll"] > -1.0
    assert (
        str(benchmark_truth("se_d0_x_linear_d1_2d"))
        == "Constant × RBF(d0) × DotProduct(d1) + White"
    )
    # where a miss comes from: both BICs on the same rows, and whether the truth was fitted
    assert np.isfinite(row["found_bic"]) and np.isfinite(row["true_bic"])
    assert row["truth_tried"] in (True, False)
    assert KernelExpr.from_json(json.loads(row["found_json"])).key == row["found"]
    # the SE-ARD truth is an ARD kernel (its structure is not an isotropic RBF)
    assert str(benchmark_truth("se_ard_two_irrelevant_4d")) == "Constant × RBF(ard) + White"
    summary = recovery_summary(rows)
    assert summary.loc[0, "recovered"] in ("0/1", "1/1")
