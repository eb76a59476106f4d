"""Metric functions against values computed by hand."""

import math

import numpy as np
import pytest
from scipy.stats import norm

from wheelgp.evaluate.metrics import coverage, mae, nlpd, r2, regression_metrics, rmse

Y = np.array([1.0, 2.0, 3.0])
MEAN = np.array([1.0, 2.0, 5.0])


def test_rmse_is_root_of_mean_squared_residual():
    assert rmse(Y, MEAN) == pytest.approx(math.sqrt(4.0 / 3.0))


def test_mae_is_mean_absolute_residual():
    assert mae(Y, MEAN) == pytest.approx(2.0 / 3.0)


def test_r2_is_one_minus_residual_over_total_sum_of_squares():
    # residual SS 4, total SS 2 about the mean 2
    assert r2(Y, MEAN) == pytest.approx(-1.0)
    assert r2(Y, Y) == 1.0


def test_r2_of_a_constant_target_is_nan():
    assert math.isnan(r2([2.0, 2.0], [1.0, 3.0]))


def test_nlpd_of_a_standard_normal_at_its_mean_is_half_log_two_pi():
    assert nlpd([0.0], [0.0], [1.0]) == pytest.approx(0.5 * math.log(2 * math.pi))


def test_nlpd_averages_the_gaussian_negative_log_density():
    # y=2 under N(0, 2^2): 0.5 ln(2 pi 4) + 0.5 (2/2)^2
    second = 0.5 * math.log(8 * math.pi) + 0.5
    expected = (0.5 * math.log(2 * math.pi) + second) / 2
    assert nlpd([0.0, 2.0], [0.0, 0.0], [1.0, 2.0]) == pytest.approx(expected)
    assert expected == pytest.approx(-norm.logpdf([0.0, 2.0], 0.0, [1.0, 2.0]).mean())


def test_nlpd_rejects_a_zero_std():
    with pytest.raises(ValueError, match="positive"):
        nlpd([0.0], [0.0], [0.0])


def test_coverage_counts_residuals_inside_1_96_std():
    y = np.array([0.0, 1.9, -1.95, 1.97, -3.0])
    # |residual| / std: 0, 1.9, 1.95 inside; 1.97 and 3 outside z = 1.95996
    assert coverage(y, np.zeros(5), np.ones(5)) == pytest.approx(3 / 5)


def test_coverage_scales_the_interval_with_each_std():
    assert coverage([3.0, 3.0], [0.0, 0.0], [1.0, 2.0]) == pytest.approx(0.5)


def test_coverage_of_calibrated_gaussian_draws_is_about_95_percent():
    rng = np.random.default_rng(0)
    std = rng.uniform(0.5, 2.0, 200_000)
    y = rng.normal(0.0, std)
    assert coverage(y, np.zeros_like(y), std) == pytest.approx(0.95, abs=0.003)


def test_metrics_reject_arrays_of_different_lengths():
    with pytest.raises(ValueError, match="different lengths"):
        rmse([1.0, 2.0], [1.0])


def test_regression_metrics_returns_every_metric():
    out = regression_metrics(Y, MEAN, np.ones(3))
    assert list(out) == ["rmse", "mae", "r2", "nlpd", "coverage95"]
    assert out["rmse"] == pytest.approx(math.sqrt(4.0 / 3.0))
    assert out["coverage95"] == pytest.approx(2 / 3)
