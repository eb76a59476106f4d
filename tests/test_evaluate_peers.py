"""Peers: trees and ridge tuned on the validation runs, the plain SE-ARD GP on the GP rows."""

import numpy as np
import pytest
from evaluate_splits import FAST_SETTINGS, FEATURES, TARGET, one_blas_thread, split_frame, splits  # noqa: F401

from wheelgp.evaluate import evaluate_peers
from wheelgp.evaluate.peers import fit_peer, hgb_candidates
from wheelgp.evaluate.settings import resolve_settings


@pytest.fixture(scope="module")
def evaluated():
    return evaluate_peers(*splits(), FEATURES, TARGET, FAST_SETTINGS)


def arrays(frame):
    return frame[FEATURES].to_numpy(), frame[TARGET].to_numpy()


def test_peers_on_full_training_split_on_the_gp_subsample_and_the_se_ard_gp(evaluated):
    results, timings, _ = evaluated
    assert list(results["model"]) == [
        "hgb",
        "linear",
        "se_ard",
        "hgb_subsample",
        "linear_subsample",
    ]
    assert list(results["n_train"]) == [120, 120, 60, 60, 60]
    assert list(timings["model"]) == list(results["model"])


def test_peers_only_on_the_full_split_when_asked():
    settings = {**FAST_SETTINGS, "peers": {"hgb_max_iter": 30, "on_subsample": False}}
    results, _, _ = evaluate_peers(*splits(), FEATURES, TARGET, settings)
    assert list(results["model"]) == ["hgb", "linear", "se_ard"]


def test_peer_std_is_its_rmse_on_the_validation_split():
    (X, y), (Xv, yv) = arrays(split_frame(200, 1)), arrays(split_frame(80, 2))
    model = fit_peer("linear", X, y, Xv, yv, resolve_settings({}), 0)
    expected = np.sqrt(np.mean((yv - model.estimator.predict(Xv)) ** 2))
    assert model.residual_std == pytest.approx(expected)


def test_ridge_alpha_is_the_one_with_the_lowest_validation_rmse():
    (X, y), (Xv, yv) = arrays(split_frame(200, 1)), arrays(split_frame(80, 2))
    settings = resolve_settings({"peers": {"ridge_alphas": [0.01, 1000.0, 1e6]}})
    model = fit_peer("linear", X, y, Xv, yv, settings, 0)
    scores = {row["alpha"]: row["validation_rmse"] for row in model.trace}
    assert model.choice["alpha"] == min(scores, key=scores.get) == 0.01


def test_boosted_trees_stop_early_on_the_validation_runs():
    (X, y), (Xv, yv) = arrays(split_frame(400, 1)), arrays(split_frame(200, 2))
    settings = resolve_settings(
        {"peers": {"hgb_max_iter": 2000, "hgb_grid": {"learning_rate": [0.3]}}}
    )
    model = fit_peer("hgb", X, y, Xv, yv, settings, 0)
    assert model.estimator.n_iter_ < 2000


def test_boosted_trees_keep_the_grid_point_with_the_lowest_validation_rmse():
    (X, y), (Xv, yv) = arrays(split_frame(300, 1)), arrays(split_frame(100, 2))
    grid = {"max_leaf_nodes": [2, 15], "min_samples_leaf": [5, 50]}
    settings = resolve_settings({"peers": {"hgb_max_iter": 50, "hgb_grid": grid}})
    model = fit_peer("hgb", X, y, Xv, yv, settings, 0)
    assert len(model.trace) == len(hgb_candidates(settings["peers"])) == 4
    best = min(model.trace, key=lambda row: row["validation_rmse"])
    assert model.choice == best
    assert model.estimator.max_leaf_nodes == best["max_leaf_nodes"]


def test_se_ard_gp_has_one_length_scale_per_input_and_its_own_std(evaluated):
    _, _, fitted = evaluated
    se_ard = fitted["models"]["se_ard"]["chosen"]
    assert (
        se_ard["config"]["n_restarts"]
        == resolve_settings(FAST_SETTINGS)["peers"]["se_ard_restarts"]
    )
    assert se_ard["kernel"].count("length_scale=[") == 1
    assert len(se_ard["theta"]) == 1 + len(FEATURES) + 1  # constant, ARD scales, noise
    assert fitted["models"]["se_ard"]["residual_std"] is None
    white = evaluated[0].set_index("model")["white_noise"]  # the GP's own; none for the trees
    assert 0 < white["se_ard"] < 1 and white[["hgb", "linear"]].isna().all()


def test_linear_peer_recovers_a_linear_target():
    frames = []
    for seed in (1, 2, 3):
        f = split_frame(100, seed, noise=0.0)
        f[TARGET] = 3.0 * f["velocity_x"] - 2.0 * f["gravity_x"] + 1.0
        frames.append(f)
    results, _, _ = evaluate_peers(*frames, FEATURES, TARGET, {"peers": {"ridge_alphas": [0.0]}})
    assert results.set_index("model").loc["linear", "rmse"] < 1e-8


def test_boosted_trees_beat_the_linear_peer_on_a_nonlinear_target(evaluated):
    results, _, _ = evaluated
    rmse = results.set_index("model")["rmse"]
    assert rmse["hgb"] < rmse["linear"]


def test_fitted_info_records_the_choice_of_each_peer(evaluated):
    _, _, fitted = evaluated
    assert set(fitted["models"]) == {"hgb", "linear", "se_ard", "hgb_subsample", "linear_subsample"}
    for name in ("hgb", "linear", "hgb_subsample", "linear_subsample"):
        assert fitted["models"][name]["residual_std"] > 0
        assert fitted["models"][name]["chosen"] in fitted["models"][name]["candidates"]


def test_changing_test_targets_changes_no_peer_choice_or_fit(evaluated):
    train, validation, test = splits()
    test[TARGET] = -10.0 * test[TARGET] + 3.0
    results, _, fitted = evaluate_peers(train, validation, test, FEATURES, TARGET, FAST_SETTINGS)
    assert fitted == evaluated[2]
    assert not np.allclose(results["rmse"], evaluated[0]["rmse"])


def test_a_peer_name_names_its_estimator_family():
    from wheelgp.evaluate.peers import make_peer, peer_family

    assert peer_family("hgb_subsample") == "hgb" and peer_family("linear") == "linear"
    assert type(make_peer("hgb_subsample", resolve_settings({}))).__name__ == (
        "HistGradientBoostingRegressor"
    )
    (X, y), (Xv, yv) = arrays(split_frame(50, 1)), arrays(split_frame(20, 2))
    with pytest.raises(ValueError, match="unknown peer 'svm'"):
        fit_peer("svm", X, y, Xv, yv, resolve_settings({}), 0)
