"""evaluate_method: the three models, the test set read only for scoring, determinism."""

import numpy as np
import pandas as pd
import pytest
from evaluate_splits import FAST_SETTINGS, FEATURES, TARGET, one_blas_thread, splits  # noqa: F401
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, DotProduct, WhiteKernel

from wheelgp.evaluate import evaluate_method
from wheelgp.evaluate.metrics import METRIC_COLUMNS


def found_kernel():
    return ConstantKernel() * RBF(np.ones(len(FEATURES))) + DotProduct() + WhiteKernel()


@pytest.fixture(scope="module")
def evaluated():
    train, validation, test = splits()
    return evaluate_method(found_kernel(), train, validation, test, FEATURES, TARGET, FAST_SETTINGS)


def test_results_have_basic_found_final_with_every_metric(evaluated):
    results, _, _ = evaluated
    assert list(results["model"]) == ["basic", "found", "final"]
    assert (results["status"] == "ok").all()
    assert np.isfinite(results[list(METRIC_COLUMNS)].to_numpy()).all()
    assert (results["n_train"] == 60).all() and (results["n_test"] == 50).all()


def test_result_table_holds_no_timings(evaluated):
    results, timings, _ = evaluated
    assert not any("seconds" in c for c in results.columns)
    assert list(timings.columns) == ["model", "train_seconds", "fit_seconds", "predict_seconds"]
    assert (timings["train_seconds"] > 0).all()


def test_a_found_kernel_that_fits_the_structure_beats_the_basic_kernel(evaluated):
    results, _, _ = evaluated
    rmse = results.set_index("model")["rmse"]
    # force_x = 2 sin(v) + g: the ARD + linear kernel is the right family
    assert rmse["found"] < rmse["basic"]
    assert rmse["found"] < 0.5  # target std about 1.7, noise 0.1


def test_final_model_is_never_worse_on_validation_than_found(evaluated):
    _, _, fitted = evaluated
    trace = pd.DataFrame(fitted["tuning"])
    protocol = trace.iloc[0]
    chosen = trace[trace["n_restarts"] == fitted["chosen"]["n_restarts"]]
    assert chosen["validation_rmse"].min() <= protocol["validation_rmse"]
    assert fitted["models"]["final"]["config"] == fitted["chosen"]


def test_the_test_set_does_not_influence_any_fit_or_choice():
    train, validation, test = splits()
    other = test.copy()
    other[TARGET] = np.random.default_rng(9).permutation(other[TARGET].to_numpy()) * 5 + 3
    _, _, fitted_a = evaluate_method(
        found_kernel(), train, validation, test, FEATURES, TARGET, FAST_SETTINGS
    )
    results_b, _, fitted_b = evaluate_method(
        found_kernel(), train, validation, other, FEATURES, TARGET, FAST_SETTINGS
    )
    assert fitted_a == fitted_b  # same kernels, hyperparameters, tuning trace and choice
    assert (results_b["r2"] < 0.5).all()  # ... while the scores did see the other targets


def test_reruns_give_equal_results(evaluated):
    train, validation, test = splits()
    results, _, fitted = evaluate_method(
        found_kernel(), train, validation, test, FEATURES, TARGET, FAST_SETTINGS
    )
    pd.testing.assert_frame_equal(results, evaluated[0])
    assert fitted == evaluated[2]


def test_another_seed_draws_another_training_subsample():
    train, validation, test = splits()
    a, _, _ = evaluate_method(
        found_kernel(), train, validation, test, FEATURES, TARGET, FAST_SETTINGS, 0
    )
    b, _, _ = evaluate_method(
        found_kernel(), train, validation, test, FEATURES, TARGET, FAST_SETTINGS, 1
    )
    assert a["rmse"].iloc[0] != b["rmse"].iloc[0]


def test_a_kernel_expression_json_is_accepted():
    kernels = pytest.importorskip("wheelgp.kernels")
    expr = kernels.parse_kernel("Constant * RBF(d0) + DotProduct(d1) + White")
    train, validation, test = splits()
    results, _, fitted = evaluate_method(
        expr.to_json(), train, validation, test, FEATURES, TARGET, FAST_SETTINGS
    )
    assert "OnDimension" in fitted["models"]["found"]["kernel"]
    assert results.set_index("model").loc["found", "rmse"] < 0.5


def test_unknown_settings_are_rejected_before_any_fit():
    train, validation, test = splits()
    with pytest.raises(ValueError, match="'tuning.restart'"):
        evaluate_method(
            found_kernel(), train, validation, test, FEATURES, TARGET, {"tuning": {"restart": [1]}}
        )
