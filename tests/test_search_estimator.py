"""KernelSearchRegressor behaves like an sklearn regressor."""

import numpy as np
import pandas as pd
import pytest
from sklearn.base import clone
from sklearn.gaussian_process.kernels import Kernel
from sklearn.utils.estimator_checks import parametrize_with_checks

from wheelgp.kernels import parse_kernel
from wheelgp.search import KernelSearchRegressor

SETTINGS = {"n_jobs": 1, "max_iter": 60, "base_kernels": ["RBF", "DotProduct"]}


def data(n=80, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, size=(n, 2)) * [1.0, 100.0]  # unequal scales: standardised inside
    y = np.sin(2 * X[:, 0]) + 0.01 * X[:, 1] + 0.05 * rng.normal(size=n)
    return X, y


def test_fit_predict_with_std_and_score():
    X, y = data()
    model = KernelSearchRegressor("forward_bic", SETTINGS).fit(X[:60], y[:60])
    mean, std = model.predict(X[60:], return_std=True)
    assert mean.shape == std.shape == (20,)
    assert np.all(std > 0)
    assert model.score(X[60:], y[60:]) > 0.9


def test_fitted_attributes_are_the_chosen_kernel_and_its_trace():
    X, y = data()
    model = KernelSearchRegressor("forward_bic", SETTINGS).fit(X, y)
    assert isinstance(model.kernel_, Kernel)
    assert isinstance(model.trace_, pd.DataFrame) and model.trace_["chosen"].sum() == 1
    assert str(model.expression_) == model.search_info_["chosen_expression"]
    assert model.search_info_["n_val"] == 16  # validation_fraction=0.2 of 80 rows


def test_get_params_and_clone_round_trip():
    model = KernelSearchRegressor("compositional", {"max_depth": 2}, random_state=4)
    params = model.get_params()
    assert params["method"] == "compositional" and params["random_state"] == 4
    assert clone(model).get_params() == params


def test_explicit_validation_set_is_used():
    X, y = data()
    model = KernelSearchRegressor("pc_compare", SETTINGS).fit(X[:50], y[:50], X[50:], y[50:])
    assert model.search_info_["n_val"] == 30
    assert model.search_info_["n_train_used"] == 50


def test_groups_hold_out_whole_runs_and_reach_the_search():
    X, y = data()
    runs = np.repeat(np.arange(10), 8)  # 10 runs of 8 rows
    model = KernelSearchRegressor("forward_bic", SETTINGS).fit(X, y, groups=runs)
    assert model.search_info_["n_val"] == 16  # validation_fraction 0.2 of 10 runs: 2 runs
    assert model.search_info_["n_val_groups"] == 2
    assert model.n_rows_final_ == 80
    explicit = KernelSearchRegressor("forward_bic", SETTINGS)
    explicit.fit(X[:60], y[:60], X[60:], y[60:], groups_val=runs[60:])
    assert explicit.search_info_["n_val_groups"] == 3
    with pytest.raises(ValueError, match="groups has 79 labels for 80 rows"):
        KernelSearchRegressor("forward_bic", SETTINGS).fit(X, y, groups=runs[1:])
    with pytest.raises(ValueError, match="no X_val was given"):
        KernelSearchRegressor("forward_bic", SETTINGS).fit(X, y, groups_val=runs)
    with pytest.raises(ValueError, match="groups_val has 19 labels for 20 rows"):
        explicit.fit(X[:60], y[:60], X[60:], y[60:], groups_val=runs[61:])


def test_same_random_state_gives_the_same_predictions():
    X, y = data()
    a = KernelSearchRegressor("forward_bic", SETTINGS, random_state=1).fit(X, y).predict(X)
    b = KernelSearchRegressor("forward_bic", SETTINGS, random_state=1).fit(X, y).predict(X)
    np.testing.assert_array_equal(a, b)


# Tiny settings: every check fits a whole (one-kernel) search; with these the
# 50-odd checks take a few seconds. No expected failures: all checks pass.
_TINY = {
    "base_kernels": ["RBF"],
    "n_jobs": 1,
    "restarts": 0,
    "max_iter": 20,
    "n_bootstrap": 20,
    "subsample": 50,
}


@pytest.mark.slow  # every check fits the estimator, that is runs a search
@parametrize_with_checks([KernelSearchRegressor("halving", _TINY)])
def test_sklearn_estimator_checks(estimator, check):
    check(estimator)


def test_final_model_conditions_on_every_row_given_beyond_the_search_subsample():
    X, y = data(n=90)
    settings = {**SETTINGS, "subsample": 30}
    model = KernelSearchRegressor("forward_bic", settings).fit(X, y)
    assert model.search_info_["n_train_used"] == 30
    assert model.n_rows_final_ == 90
    assert model.gpr_.X_train_.shape == (90, 2)


def test_final_model_includes_an_explicit_validation_set_and_caps_rows():
    X, y = data(n=90)
    model = KernelSearchRegressor("forward_bic", SETTINGS, max_rows=70).fit(
        X[:60], y[:60], X[60:], y[60:]
    )
    assert model.search_info_["n_val"] == 30
    assert model.n_rows_final_ == 70


def test_refit_re_optimises_the_found_hyperparameters_on_all_rows():
    X, y = data(n=90)
    settings = {**SETTINGS, "subsample": 30}
    kept = KernelSearchRegressor("forward_bic", settings, refit=False).fit(X, y)
    refit = KernelSearchRegressor("forward_bic", settings).fit(X, y)
    assert kept.kernel_.theta.tolist() == kept.expression_.to_sklearn().theta.tolist()
    assert refit.kernel_.theta.tolist() != kept.kernel_.theta.tolist()
    assert refit.gpr_.log_marginal_likelihood_value_ >= kept.gpr_.log_marginal_likelihood_value_
    # random starts beside the searched values: the highest likelihood of them all is kept
    one = KernelSearchRegressor("forward_bic", settings, n_restarts=0).fit(X, y)
    assert one.expression_ == refit.expression_
    assert refit.gpr_.log_marginal_likelihood_value_ >= one.gpr_.log_marginal_likelihood_value_
    assert refit.gpr_.n_restarts_optimizer == 2 and one.gpr_.n_restarts_optimizer == 0


def _check_path_choice(model):
    """The path trace: the rule of the pipeline's final model (the lowest validation
    NLPD, or with ``prefer_simpler`` the fewest hyperparameters it does not beat)."""
    path = model.path_trace_
    # the searched kernel first, then the ARD atoms and incumbents of the search's path
    assert path["candidate"].iloc[0] == model.search_info_["chosen_candidate"]
    assert set(path["candidate"][1:]) <= set(model.search_info_["path_candidates"])
    assert len(path) > 1 and path["chosen"].sum() == 1
    assert "Constant × RBF(ard) + White" in set(path["expression"])
    lowest = path.loc[path["validation_nlpd"].idxmin()]
    best = path.loc[path["chosen"]].iloc[0]
    if model.prefer_simpler:
        assert not lowest["beaten_by_lowest"] and not best["beaten_by_lowest"]
        level = path.loc[~path["beaten_by_lowest"]]
        assert best["hyperparameters"] == level["hyperparameters"].min()
    else:
        assert "beaten_by_lowest" not in path
        assert best["candidate"] == lowest["candidate"]
    assert str(model.expression_.unfitted()) == str(parse_kernel(best["expression"]).unfitted())
    return path, best


@pytest.mark.slow
def test_choose_path_keeps_the_simplest_path_kernel_the_lowest_does_not_beat():
    rng = np.random.default_rng(0)
    X = rng.uniform(-2, 2, size=(120, 3))
    y = np.sin(2 * X[:, 0]) + 0.5 * X[:, 1] ** 2 + 0.1 * rng.normal(size=120)
    settings = {"n_jobs": 1, "max_candidates": 40}
    model = KernelSearchRegressor("compositional", settings, prefer_simpler=True).fit(X, y)
    path, best = _check_path_choice(model)
    # the searched additive kernel predicts the 120 rows best out of fold, but not
    # significantly better than the plain GP, which has fewer hyperparameters
    assert path["validation_nlpd"].idxmin() == 0
    assert best["expression"] == "Constant × RBF(ard) + White"
    lowest = KernelSearchRegressor("compositional", settings).fit(X, y)  # the default
    path, best = _check_path_choice(lowest)
    assert best["candidate"] == path["candidate"].iloc[0]
    plain = KernelSearchRegressor("compositional", settings, choose_path=False).fit(X, y)
    assert plain.path_trace_ is None
    assert str(plain.expression_) == plain.search_info_["chosen_expression"]
    # a method without a path has nothing to choose among
    greedy = KernelSearchRegressor("forward_bic", SETTINGS).fit(X, y)
    assert greedy.path_trace_ is None


@pytest.mark.slow
def test_a_path_kernel_that_beats_the_se_ard_atom_is_chosen():
    # a cycle of period 1 over 40 units, sampled 3 to 4 times per period: SE cannot
    # interpolate it, a Periodic can
    rng = np.random.default_rng(1)
    X = np.column_stack([rng.uniform(0, 40, 150), rng.uniform(-1, 1, 150)])
    y = np.sin(2 * np.pi * X[:, 0]) + 0.3 * X[:, 1] + 0.1 * rng.normal(size=150)
    # standard inputs: a rank-Gauss warp would bend the cycle
    settings = {"max_candidates": 20, "input_transform": "standard"}
    model = KernelSearchRegressor("compositional", settings, prefer_simpler=True).fit(X, y)
    path, best = _check_path_choice(model)
    assert "Periodic(d0)" in best["expression"]
    assert path.set_index("expression").loc["Constant × RBF(ard) + White", "beaten_by_lowest"]
    default = KernelSearchRegressor("compositional", settings).fit(X, y)
    assert "Periodic(d0)" in _check_path_choice(default)[1]["expression"]


def test_folds_partition_the_rows_or_whole_groups():
    model = KernelSearchRegressor(cv_folds=4, random_state=3)
    folds = model._folds(30, None)
    assert len(folds) == 4
    scored = np.concatenate([test for _, test in folds])
    assert sorted(scored.tolist()) == list(range(30))  # every row scored once
    for train, test in folds:
        assert sorted(np.concatenate([train, test]).tolist()) == list(range(30))
    runs = np.repeat(np.arange(3), 10)  # fewer groups than folds: one fold per group
    folds = model._folds(30, runs)
    assert sorted(int(r) for _, test in folds for r in set(runs[test])) == [0, 1, 2]
    for train, test in folds:
        assert not set(runs[train]) & set(runs[test])  # whole groups
    with pytest.raises(ValueError, match="cv_folds"):
        KernelSearchRegressor(cv_folds=1)._folds(30, None)


def _out_of_fold_scores(model, X, y, folds, candidate):
    """A path kernel's pooled out-of-fold RMSE and NLPD, refitted fold by fold from the
    search's values."""
    import json

    from wheelgp.evaluate.metrics import nlpd, rmse
    from wheelgp.kernels import KernelExpr
    from wheelgp.search.api import transform_inputs

    row = model.trace_.loc[candidate]
    expression = KernelExpr.from_json(json.loads(row["kernel_json"]))
    mean, std = np.empty(len(y)), np.empty(len(y))
    for train, test in folds:
        gpr = model._gp(expression, float(row["alpha"]), refit=True)
        model._fit_quietly(gpr, transform_inputs(X[train], model.search_result_), y[train])
        prediction = gpr.predict(transform_inputs(X[test], model.search_result_), return_std=True)
        mean[test], std[test] = prediction
    return rmse(y, mean), nlpd(y, mean, np.maximum(std, 1e-12))


@pytest.mark.slow
def test_the_choices_are_made_on_out_of_fold_predictions_of_every_row():
    X, y = data(n=70, seed=2)
    settings = {**SETTINGS, "max_candidates": 12}
    model = KernelSearchRegressor("compositional", settings, cv_folds=3).fit(X, y)
    folds = model._folds(len(y), None)
    # the input transform: the lower pooled NLPD of the SE-ARD probe, handed to the search
    transforms = model.transform_trace_
    assert sorted(transforms["transform"]) == ["rank_gauss", "standard"]
    chosen = transforms.loc[transforms["chosen"]].iloc[0]
    assert chosen["validation_nlpd"] == transforms["validation_nlpd"].min()
    assert model.search_info_["input_transform"] == chosen["transform"]
    assert model.search_info_["input_transform_probe"] is None
    # each path kernel scored on every row, out of fold, from its own refits
    path = model.path_trace_
    assert len(path) > 1
    for _, row in path.iterrows():
        scores = _out_of_fold_scores(model, X, y, folds, int(row["candidate"]))
        expected = row[["validation_rmse", "validation_nlpd"]].to_numpy(float)
        np.testing.assert_allclose(scores, expected)
    assert path.loc[path["chosen"], "validation_nlpd"].iloc[0] == path["validation_nlpd"].min()


def test_without_folds_the_held_out_share_chooses():
    X, y = data()
    model = KernelSearchRegressor("forward_bic", SETTINGS, cv_folds=None).fit(X, y)
    assert model.transform_trace_ is None
    probe = model.search_info_["input_transform_probe"]
    assert set(probe) == {"standard", "rank_gauss"}
    # an explicit validation set makes the same choices on it
    given = KernelSearchRegressor("forward_bic", SETTINGS).fit(X[:60], y[:60], X[60:], y[60:])
    assert given.transform_trace_ is None and given.search_info_["input_transform_probe"]


def test_an_unknown_method_or_setting_is_named():
    X, y = data(n=30)
    with pytest.raises(ValueError, match="unknown search method 'bayes'"):
        KernelSearchRegressor("bayes").fit(X, y)
    with pytest.raises(ValueError, match="unknown setting 'beam_width'"):
        KernelSearchRegressor("compositional", {"beam_width": 2}).fit(X, y)
