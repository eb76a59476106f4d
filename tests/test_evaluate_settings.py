"""Evaluation settings: defaults, merging, and errors that name the key."""

import pytest

from wheelgp.evaluate import DEFAULT_EVALUATION_SETTINGS, resolve_settings


def test_no_settings_gives_the_defaults():
    assert resolve_settings(None) == DEFAULT_EVALUATION_SETTINGS


def test_a_nested_setting_keeps_the_other_nested_defaults():
    s = resolve_settings({"tuning": {"n_restarts": [0, 5]}})
    assert s["tuning"]["n_restarts"] == [0, 5]
    assert s["tuning"]["input_scaling"] == DEFAULT_EVALUATION_SETTINGS["tuning"]["input_scaling"]


def test_resolving_does_not_change_the_defaults():
    resolve_settings({"learning_curve": {"sizes": [10]}})
    assert DEFAULT_EVALUATION_SETTINGS["learning_curve"]["sizes"] == [20, 50, 100, 200, 400]


def test_an_unknown_key_is_an_error_naming_it():
    with pytest.raises(ValueError, match="'train_subsampel'"):
        resolve_settings({"train_subsampel": 100})


def test_an_unknown_nested_key_is_an_error_naming_its_path():
    with pytest.raises(ValueError, match="'tuning.restarts'"):
        resolve_settings({"tuning": {"restarts": [0]}})


def test_an_unknown_criterion_is_an_error():
    with pytest.raises(ValueError, match="'criterion'"):
        resolve_settings({"criterion": "test_rmse"})


def test_an_invalid_tuning_value_is_an_error_naming_the_option():
    with pytest.raises(ValueError, match="'tuning.input_scaling'"):
        resolve_settings({"tuning": {"input_scaling": ["minmax"]}})
    with pytest.raises(ValueError, match="'tuning.noise_floor'"):
        resolve_settings({"tuning": {"noise_floor": [-1.0]}})


def test_train_subsample_may_be_null_but_not_zero():
    assert resolve_settings({"train_subsample": None})["train_subsample"] is None
    with pytest.raises(ValueError, match="'train_subsample'"):
        resolve_settings({"train_subsample": 0})


def test_a_given_hgb_grid_replaces_the_default_grid():
    settings = resolve_settings({"peers": {"hgb_grid": {"max_depth": [3, None]}}})
    assert settings["peers"]["hgb_grid"] == {"max_depth": [3, None]}
    assert settings["peers"]["ridge_alphas"] == DEFAULT_EVALUATION_SETTINGS["peers"]["ridge_alphas"]


def test_an_hgb_grid_axis_that_is_no_tree_setting_is_an_error():
    with pytest.raises(ValueError, match="peers.hgb_grid"):
        resolve_settings({"peers": {"hgb_grid": {"loss": ["absolute_error"]}}})
