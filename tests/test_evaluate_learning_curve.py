"""Learning curves: nested seeded subsets, capped sizes, fraction of the full-size score."""

import numpy as np
import pandas as pd
import pytest
from evaluate_splits import FAST_SETTINGS, FEATURES, TARGET, one_blas_thread, splits  # noqa: F401
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

from wheelgp.evaluate import evaluate_method, final_model_spec, learning_curve
from wheelgp.evaluate.learning_curves import curve_sizes
from wheelgp.gp.fit import FitConfig


def kernel():
    return ConstantKernel() * RBF(np.ones(3)) + WhiteKernel()


@pytest.fixture(scope="module")
def curve():
    train, _, test = splits()
    return learning_curve(kernel(), train, test, FEATURES, TARGET, FAST_SETTINGS)


def test_one_row_per_size_and_seed(curve):
    assert len(curve) == 3 * 2
    assert sorted(set(curve["size"])) == [10, 30, 60]
    assert sorted(set(curve["seed"])) == [0, 1]
    assert (curve["status"] == "ok").all()


def test_sizes_are_capped_at_the_training_rows():
    assert curve_sizes([20, 50, 500, 1000], 120) == [20, 50, 120]


def test_fraction_of_full_is_one_on_average_at_the_largest_size(curve):
    largest = curve[curve["size"] == curve["size"].max()]
    assert largest["fraction_of_full"].mean() == pytest.approx(1.0)
    np.testing.assert_allclose(
        curve["fraction_of_full"], curve["r2"] / largest["r2"].mean(), rtol=1e-12
    )


def test_more_data_scores_better_on_average(curve):
    means = curve.groupby("size")["r2"].mean()
    assert means.loc[60] > means.loc[10]


def test_curve_is_deterministic(curve):
    train, _, test = splits()
    again = learning_curve(kernel(), train, test, FEATURES, TARGET, FAST_SETTINGS)
    pd.testing.assert_frame_equal(curve, again)


def test_final_model_spec_restores_the_tuned_hyperparameters():
    train, validation, test = splits()
    _, _, fitted = evaluate_method(
        kernel(), train, validation, test, FEATURES, TARGET, FAST_SETTINGS
    )
    restored, config, alpha = final_model_spec(kernel(), fitted)
    np.testing.assert_allclose(restored.theta, fitted["models"]["final"]["theta"])
    assert config == FitConfig(**fitted["chosen"])
    assert alpha == fitted["models"]["final"]["alpha"] == 1e-10
