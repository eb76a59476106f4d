"""Peers: gradient-boosted trees and ridge regression with a validation residual std."""

import numpy as np
import pytest
from evaluate_splits import FAST_SETTINGS, FEATURES, TARGET, one_blas_thread, split_frame, splits  # noqa: F401

from wheelgp.evaluate import evaluate_peers
from wheelgp.evaluate.peers import fit_peer


@pytest.fixture(scope="module")
def evaluated():
    return evaluate_peers(*splits(), FEATURES, TARGET, FAST_SETTINGS)


def test_peers_on_full_training_split_and_on_the_gp_subsample(evaluated):
    results, timings, _ = evaluated
    assert list(results["model"]) == ["hgb", "linear", "hgb_subsample", "linear_subsample"]
    assert list(results["n_train"]) == [120, 120, 60, 60]
    assert list(timings["model"]) == list(results["model"])


def test_peers_only_on_the_full_split_when_asked(evaluated):
    settings = {**FAST_SETTINGS, "peers": {"hgb_max_iter": 30, "on_subsample": False}}
    results, _, _ = evaluate_peers(*splits(), FEATURES, TARGET, settings)
    assert list(results["model"]) == ["hgb", "linear"]


def test_peer_std_is_its_rmse_on_the_validation_split():
    train, validation = split_frame(200, 1), split_frame(80, 2)
    X, y = train[FEATURES].to_numpy(), train[TARGET].to_numpy()
    Xv, yv = validation[FEATURES].to_numpy(), validation[TARGET].to_numpy()
    from wheelgp.evaluate.settings import resolve_settings

    model = fit_peer("linear", X, y, Xv, yv, resolve_settings({}), 0)
    expected = np.sqrt(np.mean((yv - model.estimator.predict(Xv)) ** 2))
    assert model.residual_std == pytest.approx(expected)


def test_linear_peer_recovers_a_linear_target():
    frames = []
    for seed in (1, 2, 3):
        f = split_frame(100, seed, noise=0.0)
        f[TARGET] = 3.0 * f["velocity_x"] - 2.0 * f["gravity_x"] + 1.0
        frames.append(f)
    results, _, _ = evaluate_peers(*frames, FEATURES, TARGET, {"peers": {"ridge_alpha": 0.0}})
    assert results.set_index("model").loc["linear", "rmse"] < 1e-8


def test_boosted_trees_beat_the_linear_peer_on_a_nonlinear_target(evaluated):
    results, _, _ = evaluated
    rmse = results.set_index("model")["rmse"]
    assert rmse["hgb"] < rmse["linear"]


def test_fitted_info_records_the_residual_std_of_each_peer(evaluated):
    _, _, fitted = evaluated
    assert set(fitted["models"]) == {"hgb", "linear", "hgb_subsample", "linear_subsample"}
    assert all(m["residual_std"] > 0 for m in fitted["models"].values())
