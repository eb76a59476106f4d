"""The recovery benchmark runs end to end on one small case (the full one: ``--benchmark``)."""

import json

import numpy as np
import pandas as pd
import pytest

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
    # a recovered structure was fitted on the way, so the truth counts as tried
    assert row["truth_tried"] or not row["recovered"]
    assert KernelExpr.from_json(json.loads(row["found_json"])).key == row["found"]
    # the SE-ARD truth is an ARD kernel (its structure is not an isotropic RBF)
    assert str(benchmark_truth("se_ard_two_irrelevant_4d")) == "Constant × RBF(ard) + White"
    summary = recovery_summary(rows)
    assert summary.loc[0, "recovered"] == f"{int(row['recovered'])}/1"


def test_recovery_summary_counts_seeds_and_attributes_misses_to_the_criterion():
    """Two of three seeds recovered; the miss fitted the truth and found it worse by BIC."""
    base = {"case": "c", "method": "m", "truth_tried": True, "found_bic": 10.0}
    rows = pd.DataFrame(
        [
            {**base, "seed": 0, "recovered": True, "true_bic": 10.0, "heldout_ll": -0.5},
            {**base, "seed": 1, "recovered": True, "true_bic": 10.0, "heldout_ll": -0.7},
            {**base, "seed": 2, "recovered": False, "true_bic": 12.0, "heldout_ll": -0.9},
        ]
    ).assign(true_heldout_ll=-0.6, extrap_rmse=1.0, true_extrap_rmse=0.5, seconds=1.0)
    summary = recovery_summary(rows).iloc[0]
    assert summary["recovered"] == "2/3"
    assert summary["within_0.02"] == 2  # the miss is 0.3 nats/point worse than the truth
    assert summary["worst_ll_gap_missed"] == pytest.approx(0.3)
    assert summary["missed_truth_worse_bic"] == 1
    assert summary["heldout_ll"] == pytest.approx(-0.7)
