"""The GP fitting protocol: kernels, noise floors, subsamples, tuning candidates."""

import inspect

import numpy as np
import pytest
from evaluate_splits import FEATURES, TARGET, one_blas_thread, split_frame  # noqa: F401
from sklearn.gaussian_process.kernels import (
    RBF,
    ConstantKernel,
    ExpSineSquared,
    Matern,
    WhiteKernel,
)

from wheelgp.evaluate.models import (
    basic_kernel,
    design_matrix,
    fit_validation_variance,
    tune_final,
    tuning_candidates,
    with_validation_variance,
)
from wheelgp.evaluate.settings import resolve_settings
from wheelgp.gp.fit import (
    PROTOCOL,
    FitConfig,
    fit_gp,
    make_scaler,
    predict_gp,
    subsample_rows,
    with_length_scale_floor,
    with_noise_floor,
)


def test_basic_kernel_is_constant_times_rbf_plus_white():
    kernel = basic_kernel()
    assert isinstance(kernel.k1.k1, ConstantKernel)
    assert isinstance(kernel.k1.k2, RBF)
    assert isinstance(kernel.k2, WhiteKernel)
    assert kernel.n_dims == 3


def test_basic_kernel_with_ard_has_one_length_scale_per_input():
    assert basic_kernel(4, ard=True).n_dims == 2 + 4


def test_noise_floor_raises_the_lower_bound_and_start_of_every_white_kernel():
    kernel = ConstantKernel() * RBF() + WhiteKernel(1e-6, (1e-8, 1.0))
    floored = with_noise_floor(kernel, 1e-3)
    assert floored.k2.noise_level_bounds == (1e-3, 1.0)
    assert floored.k2.noise_level == pytest.approx(1e-3)
    assert kernel.k2.noise_level_bounds == (1e-8, 1.0)  # the original is untouched


def test_noise_floor_reaches_a_white_kernel_inside_a_wrapper():
    kernels = pytest.importorskip("wheelgp.kernels")
    kernel = RBF() + kernels.OnDimension(WhiteKernel(1e-6, (1e-8, 1.0)), 0)
    assert with_noise_floor(kernel, 1e-2).k2.kernel.noise_level_bounds == (1e-2, 1.0)


def test_length_scale_floor_bounds_every_distance_kernel_but_not_a_periodic_one():
    kernel = RBF([0.05, 3.0]) + Matern(0.01, nu=2.5) * ExpSineSquared(0.01, 1.0)
    floored = with_length_scale_floor(kernel, 0.2)
    np.testing.assert_allclose(floored.k1.length_scale, [0.2, 3.0])  # raised to the floor
    assert floored.k1.length_scale_bounds[0] == 0.2
    assert floored.k2.k1.length_scale == 0.2 and floored.k2.k1.length_scale_bounds[0] == 0.2
    assert floored.k2.k2.length_scale == 0.01  # a periodic length scale is not a distance
    assert kernel.k1.length_scale[0] == 0.05  # the original is untouched
    assert with_length_scale_floor(kernel, None).k1.length_scale_bounds == (1e-5, 1e5)


def test_a_fit_with_a_length_scale_floor_keeps_every_length_scale_above_it():
    X = np.linspace(-2, 2, 60)[:, None]
    y = np.sign(X[:, 0]) + 0.01 * np.random.default_rng(0).normal(size=60)  # a step: short ls
    free = fit_gp(ConstantKernel() * RBF() + WhiteKernel(), X, y)
    floored = fit_gp(
        ConstantKernel() * RBF() + WhiteKernel(), X, y, FitConfig(length_scale_floor=0.5)
    )
    assert free.kernel_.k1.k2.length_scale < 0.5 <= floored.kernel_.k1.k2.length_scale
    assert "length_scale_floor=0.5" in floored.config.label()


def test_subsample_is_seeded_sorted_and_of_the_requested_size():
    a = subsample_rows(1000, 50, random_state=7)
    assert len(a) == 50 and len(set(a)) == 50
    assert np.all(np.diff(a) > 0)
    np.testing.assert_array_equal(a, subsample_rows(1000, 50, random_state=7))
    assert not np.array_equal(a, subsample_rows(1000, 50, random_state=8))


def test_subsample_larger_than_the_data_keeps_every_row():
    np.testing.assert_array_equal(subsample_rows(10, 50, 0), np.arange(10))
    np.testing.assert_array_equal(subsample_rows(10, None, 0), np.arange(10))


def test_design_matrix_names_a_missing_column_and_the_split():
    frame = split_frame(10, 0).drop(columns=["gravity_x"])
    with pytest.raises(ValueError, match="validation.*gravity_x"):
        design_matrix(frame, FEATURES, TARGET, "validation")


def test_design_matrix_names_the_row_and_column_of_a_nan():
    frame = split_frame(10, 0)
    frame.loc[4, "coordinate_z"] = np.nan
    with pytest.raises(ValueError, match="train row 4 column 'coordinate_z'"):
        design_matrix(frame, FEATURES, TARGET, "train")


def test_one_at_a_time_tuning_varies_one_option_from_the_protocol():
    tuning = resolve_settings({})["tuning"]  # restarts [0,1], floor [None,1e-3], rank_gauss
    candidates = tuning_candidates(tuning)
    assert candidates[0] == PROTOCOL
    assert candidates[1:] == [
        FitConfig(n_restarts=1),
        FitConfig(noise_floor=1e-3),
        FitConfig(input_scaling="rank_gauss"),
    ]


def _rank_one_kernel():
    return ConstantKernel(1e12, "fixed") * RBF(10.0, "fixed")  # rank one, no noise


def test_a_numerically_singular_fit_is_recorded_not_raised():
    X = np.linspace(0, 1, 30)[:, None]
    config = FitConfig(normalize_y=False)
    model = fit_gp(_rank_one_kernel(), X, np.sin(X[:, 0]), config, jitter=[1e-10])
    assert not model.ok
    assert model.status.startswith("failed: alpha=1e-10: LinAlgError")


def test_the_jitter_ladder_rescues_a_singular_fit_and_records_its_alpha():
    X = np.linspace(0, 1, 30)[:, None]
    model = fit_gp(_rank_one_kernel(), X, np.sin(X[:, 0]), FitConfig(normalize_y=False))
    assert model.ok
    assert model.alpha == 1e-3  # 1e-10 and 1e-6 both fail on a rank-one K scaled by 1e12
    assert model.summary()["alpha"] == 1e-3


def test_prediction_std_includes_the_white_noise():
    X = np.linspace(-2, 2, 40)[:, None]
    y = np.sin(X[:, 0]) + 0.3 * np.random.default_rng(0).normal(size=40)
    model = fit_gp(ConstantKernel() * RBF() + WhiteKernel(), X, y)
    _, std = predict_gp(model, X, chunk=7)
    noise = model.kernel_.k2.noise_level * np.var(y)  # normalize_y: noise in target units
    assert np.all(std**2 >= noise * 0.999)


def test_tuning_functions_take_no_test_set():
    from wheelgp.evaluate.evaluate import fit_models

    for function in (tune_final, fit_models, fit_gp):
        names = " ".join(inspect.signature(function).parameters)
        assert "test" not in names, function.__name__


def test_tuning_keeps_the_candidate_with_the_lowest_criterion():
    train, validation = split_frame(60, 1), split_frame(40, 2)
    X, y = design_matrix(train, FEATURES, TARGET, "train")
    Xv, yv = design_matrix(validation, FEATURES, TARGET, "validation")
    for criterion in ("validation_rmse", "validation_nlpd"):
        settings = resolve_settings(
            {"criterion": criterion, "tuning": {"n_restarts": [0, 1], "noise_floor": [None, 0.5]}}
        )
        kernel = ConstantKernel() * RBF(np.ones(3)) + WhiteKernel()
        best, trace = tune_final(kernel, X, y, Xv, yv, settings, random_state=0)
        assert trace[criterion].nunique() > 1  # the choice is not trivial
        chosen = trace.loc[trace["chosen"]].iloc[0]
        assert chosen[criterion] == trace[criterion].min()
        assert best.config.noise_floor == (None if np.isnan(chosen["noise_floor"]) else 0.5)


def test_rank_gauss_inputs_are_standard_normal_on_the_training_rows_and_keep_order():
    rng = np.random.default_rng(0)
    X = np.column_stack([rng.standard_cauchy(500), np.exp(3 * rng.normal(size=500))])
    scaler = make_scaler("rank_gauss").fit(X)
    Z = scaler.transform(X)
    np.testing.assert_allclose(Z.mean(axis=0), 0.0, atol=0.02)
    np.testing.assert_allclose(np.median(Z, axis=0), 0.0, atol=0.01)
    assert np.all(np.abs(Z) < 6)  # the Cauchy column's tails are pulled in
    order = np.argsort(X[:, 0])
    assert np.all(np.diff(Z[order, 0]) >= 0)


def test_rank_gauss_is_the_quantile_map_inside_the_training_range_and_linear_beyond():
    from sklearn.preprocessing import QuantileTransformer

    rng = np.random.default_rng(1)
    X = np.column_stack([rng.uniform(size=300), rng.exponential(size=300)])
    scaler = make_scaler("rank_gauss").fit(X)
    inside = np.vstack([X, X.min(axis=0), X.max(axis=0), X.mean(axis=0)])
    sklearn_map = QuantileTransformer(output_distribution="normal", n_quantiles=300).fit(X)
    np.testing.assert_array_equal(scaler.transform(inside), sklearn_map.transform(inside))
    np.testing.assert_allclose(scaler.tail_scale_, X.std(axis=0))
    edge = scaler.transform(X.max(axis=0)[None])[0]
    steps = X.max(axis=0) + np.outer([0.5, 1.0, 2.0], X.std(axis=0))
    # one training standard deviation past the largest value is one unit past its image
    np.testing.assert_allclose(scaler.transform(steps) - edge, [[0.5] * 2, [1.0] * 2, [2.0] * 2])
    low = scaler.transform((X.min(axis=0) - 3 * X.std(axis=0))[None])[0]
    np.testing.assert_allclose(low, scaler.transform(X.min(axis=0)[None])[0] - 3.0)


def test_a_rank_gauss_gp_goes_back_to_its_prior_far_beyond_its_training_range():
    """Past the training range the GP sees rows as far out as standardisation would put
    them: its std grows to the prior's there instead of staying at the edge's."""
    X = np.linspace(0, 10, 60)[:, None]
    y = np.sin(X[:, 0]) + 0.05 * np.random.default_rng(0).normal(size=60)
    kernel = ConstantKernel() * RBF() + WhiteKernel(1e-2)
    model = fit_gp(kernel, X, y, FitConfig(input_scaling="rank_gauss"))
    _, edge_std = predict_gp(model, X[-1:])
    _, far_std = predict_gp(model, np.array([[10.5], [15.0], [40.0]]))
    prior = np.std(y) * np.sqrt(model.kernel_.k1.k1.constant_value + model.white_noise)
    assert far_std[0] > edge_std[0]
    np.testing.assert_allclose(far_std[1:], prior, rtol=0.02)


def test_white_noise_is_the_fitted_noise_over_the_targets_variance():
    X = np.linspace(-2, 2, 40)[:, None]
    y = 5.0 * (np.sin(X[:, 0]) + 0.3 * np.random.default_rng(0).normal(size=40))
    kernel = ConstantKernel() * RBF() + WhiteKernel()
    normalised = fit_gp(kernel, X, y)
    assert normalised.white_noise == normalised.kernel_.k2.noise_level  # already a fraction
    raw = fit_gp(kernel, X, y, FitConfig(normalize_y=False))
    assert raw.white_noise == pytest.approx(raw.kernel_.k2.noise_level / np.var(y))
    assert 0.01 < raw.white_noise < 0.2 and 0.01 < normalised.white_noise < 0.2
    assert fit_gp(ConstantKernel() * RBF(), X, y).white_noise is None  # no white noise
    assert fit_gp(_rank_one_kernel(), X, y, jitter=[1e-10]).white_noise is None  # failed


def test_the_validation_variance_is_what_held_out_residuals_add_to_the_predicted():
    rng = np.random.default_rng(0)
    n, s = 40_000, np.full(40_000, 0.5)
    mean = rng.normal(size=n)
    y = mean + rng.normal(size=n) * np.sqrt(0.25 + 0.6)  # 0.6 more than predicted
    assert fit_validation_variance(y, mean, s) == pytest.approx(0.6, rel=0.03)
    # residuals the intervals already cover add nothing
    covered = mean + rng.normal(size=n) * 0.4
    assert fit_validation_variance(covered, mean, s) == 0.0
    assert fit_validation_variance(mean, mean, s) == 0.0  # a perfect mean


def test_with_validation_variance_widens_the_intervals_and_keeps_the_mean():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(60, 2))
    y = np.sin(X[:, 0]) + 0.05 * rng.normal(size=60)
    model = fit_gp(basic_kernel(2, ard=True), X, y, FitConfig())
    X_val = rng.normal(size=(40, 2))
    y_val = np.sin(X_val[:, 0]) + 0.8 * rng.normal(size=40)  # noisier than training
    settings = resolve_settings({})
    assert settings["validation_variance"] is True  # the studies' default
    widened = with_validation_variance(model, X_val, y_val, settings)
    mean, std = predict_gp(model, X_val)
    assert widened.validation_variance == pytest.approx(fit_validation_variance(y_val, mean, std))
    assert widened.validation_variance > 0.3
    wide_mean, wide_std = predict_gp(widened, X_val)
    np.testing.assert_array_equal(wide_mean, mean)
    np.testing.assert_allclose(wide_std**2, std**2 + widened.validation_variance)
    assert widened.summary()["validation_variance"] == widened.validation_variance
    off = resolve_settings({"validation_variance": False})
    assert with_validation_variance(model, X_val, y_val, off) is model
