"""Sparse GPs in the evaluation stage: the model-kind switch, results and learning curves."""

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from evaluate_splits import FAST_SETTINGS, FEATURES, TARGET, one_blas_thread, splits  # noqa: F401
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, DotProduct, WhiteKernel

import wheelgp.evaluate.evaluate as evaluate_module
from wheelgp.evaluate import evaluate_method, evaluate_peers, learning_curve, resolve_settings
from wheelgp.gp.fit import FitConfig, FittedGP

# every test fits sparse and exact GPs through the evaluation stage
pytestmark = pytest.mark.slow

SPARSE = {"exact_row_limit": 100, "inducing": 16, "max_iter": 5, "max_iter_choices": []}
SETTINGS = {**FAST_SETTINGS, "sparse": SPARSE}


def found_kernel():
    return ConstantKernel() * RBF(np.ones(len(FEATURES))) + DotProduct() + WhiteKernel()


@pytest.fixture(scope="module")
def evaluated():
    train, validation, test = splits()  # 120 training rows, above the limit of 100
    return evaluate_method(found_kernel(), train, validation, test, FEATURES, TARGET, SETTINGS)


def test_above_the_row_limit_the_models_are_sparse_on_every_training_row(evaluated):
    results, _, fitted = evaluated
    by_model = results.set_index("model")
    for name in ("basic", "found", "final"):
        assert by_model.loc[name, "model_kind"] == "sparse"
        assert by_model.loc[name, "inducing"] == 16
        assert by_model.loc[name, "n_train"] == 120
        assert fitted["models"][name]["kind"] == "sparse"
    assert np.isfinite(by_model.loc[["basic", "found", "final"], "nlpd"]).all()


def test_the_exact_subsample_models_stay_in_the_results_for_the_comparison(evaluated):
    results, timings, _ = evaluated
    exact = results[results["model"].str.endswith("_exact")].set_index("model")
    assert list(exact.index) == ["basic_exact", "found_exact", "final_exact"]
    assert (exact["model_kind"] == "exact").all() and exact["inducing"].isna().all()
    assert (exact["n_train"] == 60).all()
    assert list(timings["model"]) == list(results["model"])


def test_a_sparse_model_costs_its_exact_start_plus_its_own_fit(evaluated):
    _, timings, _ = evaluated
    t = timings.set_index("model")
    assert t.loc["found", "train_seconds"] > t.loc["found_exact", "fit_seconds"]
    assert t.loc["found", "train_seconds"] > t.loc["found", "fit_seconds"]


def test_at_or_below_the_row_limit_only_exact_models_are_fitted():
    train, validation, test = splits()
    settings = {**FAST_SETTINGS, "sparse": {**SPARSE, "exact_row_limit": 120}}
    results, _, _ = evaluate_method(
        found_kernel(), train, validation, test, FEATURES, TARGET, settings
    )
    assert list(results["model"]) == ["basic", "found", "final"]
    assert (results["model_kind"] == "exact").all() and results["inducing"].isna().all()


def test_above_the_row_limit_the_se_ard_peer_is_sparse_on_the_same_rows_as_the_gp_models():
    results, timings, fitted = evaluate_peers(*splits(), FEATURES, TARGET, SETTINGS)
    by_model = results.set_index("model")
    assert by_model.loc["se_ard", "model_kind"] == "sparse"
    assert by_model.loc["se_ard", "inducing"] == 16
    assert by_model.loc["se_ard", "n_train"] == 120  # every training row, as basic/found/final
    assert by_model.loc["se_ard_exact", "model_kind"] == "exact"
    assert by_model.loc["se_ard_exact", "n_train"] == 60
    assert by_model.loc["hgb", "model_kind"] == "peer"
    assert fitted["models"]["se_ard"]["chosen"]["kind"] == "sparse"
    t = timings.set_index("model")
    assert t.loc["se_ard", "fit_seconds"] > t.loc["se_ard_exact", "fit_seconds"]
    assert np.isfinite(by_model.loc[["se_ard", "se_ard_exact"], "nlpd"]).all()


def test_the_final_model_and_the_se_ard_peer_take_the_inducing_count_validation_prefers(
    evaluated,
):
    assert evaluated[2]["sparse_choice"] == []  # one option: no choice
    train, validation, test = splits()
    sparse = {**SPARSE, "max_iter": 0, "inducing": 2, "inducing_choices": [2, 40]}
    settings = {**FAST_SETTINGS, "sparse": sparse}
    results, timings, fitted = evaluate_method(
        found_kernel(), train, validation, test, FEATURES, TARGET, settings
    )
    trace = fitted["sparse_choice"]
    assert [row["inducing"] for row in trace] == [2, 40]  # `inducing` first, once
    assert [row["max_iter"] for row in trace] == [0, 0]
    assert [row["chosen"] for row in trace] == [False, True]  # 2 points explain little
    assert trace[1]["validation_nlpd"] < trace[0]["validation_nlpd"]
    by_model = results.set_index("model")
    assert by_model.loc["final", "inducing"] == 40
    assert by_model.loc["found", "inducing"] == by_model.loc["basic", "inducing"] == 2
    t = timings.set_index("model")  # the final model's cost includes the refit it did not keep
    assert t.loc["final", "train_seconds"] > t.loc["final", "fit_seconds"] + trace[0]["seconds"]
    peers, _, peer_fitted = evaluate_peers(train, validation, test, FEATURES, TARGET, settings)
    peer_trace = peer_fitted["models"]["se_ard"]["chosen"]["sparse_choice"]
    chosen = [row["inducing"] for row in peer_trace if row["chosen"]]
    assert peers.set_index("model").loc["se_ard", "inducing"] == chosen[0]


def _choose(monkeypatch, settings, predictions, status=None):
    """``choose_sparse`` on 20 validation rows of 10 runs (y = 0), each option refitted
    as a stand-in whose validation prediction is ``predictions[(m, max_iter)]``."""
    status = status or {}

    def refit(start, X, y, settings, random_state, runs):
        option = (settings["sparse"]["inducing"], settings["sparse"]["max_iter"])
        return replace(
            start,
            kind="sparse",
            inducing=option[0],
            status=status.get(option, "ok"),
            fit_seconds=float(option[0]),
            info={"option": option},
        )

    def predict(model, X, settings):
        return predictions[model.info["option"]] if model.ok else None

    monkeypatch.setattr(evaluate_module, "refit_sparse", refit)
    monkeypatch.setattr(evaluate_module, "validation_prediction", predict)
    start = FittedGP(pipeline=None, config=FitConfig(), n_train=10, fit_seconds=1.0)
    y, runs = np.zeros(20), np.repeat(np.arange(10), 2)
    deployed = refit(start, None, None, settings, 0, None)
    return evaluate_module.choose_sparse(
        start, deployed, None, None, None, y, settings, validation_runs=runs
    )


def _constant(mean, std, n=20):
    return np.full(n, mean), np.full(n, std)


def test_the_inducing_count_is_chosen_on_the_log_score_not_on_the_criterion(monkeypatch):
    # m = 40 has the worse validation RMSE (the default criterion) but the better NLPD,
    # on every validation run: the interval of the difference excludes zero
    sparse = {"inducing": 2, "inducing_choices": [40], "max_iter_choices": []}
    settings = resolve_settings({"sparse": sparse})
    assert settings["criterion"] == "validation_rmse"
    predictions = {(2, 0): _constant(0.1, 0.01), (40, 0): _constant(0.2, 0.2)}
    model, trace = _choose(monkeypatch, settings, predictions)
    assert model.inducing == 40 and [row["chosen"] for row in trace] == [False, True]
    assert trace[0]["validation_rmse"] < trace[1]["validation_rmse"]
    assert trace[0]["beaten_by_lowest"] and not trace[1]["beaten_by_lowest"]
    assert model.info["start_seconds"] == 2.0  # the refit not kept counts


def test_iterations_are_taken_only_where_the_validation_runs_prefer_them(monkeypatch):
    # ten iterations: sharper on five validation runs, wider on the other five; their
    # mean NLPD is the lower, by less than the runs disagree (the interval spans zero)
    std = np.repeat([0.5, 1.9], 10)
    predictions = {(256, 0): _constant(0.0, 1.0), (256, 10): (np.zeros(20), std)}
    choices = {"sparse": {"max_iter_choices": [10]}}
    model, trace = _choose(monkeypatch, resolve_settings(choices), predictions)
    assert trace[1]["validation_nlpd"] < trace[0]["validation_nlpd"]
    assert [row["chosen"] for row in trace] == [True, False]
    assert model.info["option"] == (256, 0)
    # without the claim rule the lowest wins, whatever the margin
    lowest = resolve_settings({**choices, "tuning": {"prefer_simpler": False}})
    model, trace = _choose(monkeypatch, lowest, predictions)
    assert [row["chosen"] for row in trace] == [False, True]
    assert model.info["option"] == (256, 10)
    # a larger m fits nothing more: it needs no more than the lower NLPD
    sizes = {"sparse": {"inducing_choices": [512], "max_iter_choices": []}}
    predictions[(512, 0)] = predictions.pop((256, 10))
    model, trace = _choose(monkeypatch, resolve_settings(sizes), predictions)
    assert [row["chosen"] for row in trace] == [False, True]
    assert model.info["option"] == (512, 0)


def test_the_sparse_options_vary_one_setting_at_a_time_from_the_first():
    sparse = {"inducing": 256, "max_iter": 0, "inducing_choices": [256, 512]}
    settings = resolve_settings({"sparse": {**sparse, "max_iter_choices": [0, 10]}})
    assert evaluate_module.sparse_options(settings) == [
        {"inducing": 256, "max_iter": 0},
        {"inducing": 512, "max_iter": 0},
        {"inducing": 256, "max_iter": 10},
    ]
    # the library default: the exact fit's hyperparameters, or ten iterations of the bound
    assert evaluate_module.sparse_options(resolve_settings({})) == [
        {"inducing": 256, "max_iter": 0},
        {"inducing": 256, "max_iter": 10},
    ]


def test_iterations_of_the_bound_are_an_option_the_validation_runs_take_or_leave():
    train, validation, test = splits()
    sparse = {**SPARSE, "max_iter": 0, "max_iter_choices": [10]}
    settings = {**FAST_SETTINGS, "sparse": sparse}
    results, _, fitted = evaluate_method(
        found_kernel(), train, validation, test, FEATURES, TARGET, settings
    )
    trace = fitted["sparse_choice"]
    assert [(row["inducing"], row["max_iter"]) for row in trace] == [(16, 0), (16, 10)]
    # the iterations move the hyperparameters: other scores
    assert trace[0]["validation_nlpd"] != pytest.approx(trace[1]["validation_nlpd"])
    best = min(range(2), key=lambda i: trace[i]["validation_nlpd"])
    assert [row["chosen"] for row in trace] == [i == best for i in range(2)]
    final = results.set_index("model").loc["final"]
    assert final["white_noise"] == pytest.approx(trace[best]["white_noise"])
    exact = results.set_index("model").loc["final_exact"]
    if best == 0:  # without iterations the sparse model keeps the exact fit's noise
        assert final["white_noise"] == pytest.approx(exact["white_noise"])


def test_an_option_whose_fit_fails_is_never_chosen(monkeypatch):
    settings = resolve_settings({"sparse": {"max_iter_choices": [10, 30]}})
    failed = "failed: LinAlgError: not positive definite"
    predictions = {(256, 0): _constant(0.5, 1.0)}  # worse than any fit would be
    status = {(256, 10): failed, (256, 30): failed}
    model, trace = _choose(monkeypatch, settings, predictions, status)
    assert model.ok and model.info["option"] == (256, 0)
    assert [row["chosen"] for row in trace] == [True, False, False]
    assert [row["status"] for row in trace] == ["ok", failed, failed]
    assert np.isnan(trace[1]["validation_nlpd"])


def test_the_deployed_final_model_and_se_ard_carry_the_validation_variance():
    train, validation, test = splits()
    # validation runs that miss by more than the training runs do: a variance to add
    noise = np.random.default_rng(3).normal(0.0, validation[TARGET].std(), len(validation))
    validation = validation.assign(**{TARGET: validation[TARGET] + noise})
    settings = {**SETTINGS, "validation_variance": False}
    *_, own = evaluate_method(
        found_kernel(), train, validation, test, FEATURES, TARGET, settings,
        return_predictions=True,
    )  # fmt: skip
    *_, fitted, widened = evaluate_method(
        found_kernel(), train, validation, test, FEATURES, TARGET, SETTINGS,
        return_predictions=True,
    )  # fmt: skip
    v = fitted["models"]["final"]["validation_variance"]
    assert v > 0
    for name in ("final", "final_exact", "basic"):
        np.testing.assert_allclose(widened[name][0], own[name][0])  # the means
    np.testing.assert_allclose(widened["final"][1] ** 2, own["final"][1] ** 2 + v)
    for name in ("final_exact", "basic", "found"):  # the fits as they are
        np.testing.assert_allclose(widened[name][1], own[name][1])
        assert "validation_variance" not in fitted["models"][name]
    peers, _, peer_fitted = evaluate_peers(train, validation, test, FEATURES, TARGET, SETTINGS)
    chosen = peer_fitted["models"]["se_ard"]["chosen"]
    assert chosen["validation_variance"] > 0
    off, _, _ = evaluate_peers(train, validation, test, FEATURES, TARGET, settings)
    nlpd = {"on": peers.set_index("model")["nlpd"], "off": off.set_index("model")["nlpd"]}
    assert nlpd["on"]["se_ard_exact"] == pytest.approx(nlpd["off"]["se_ard_exact"])


def test_sparse_results_are_deterministic(evaluated):
    train, validation, test = splits()
    again, _, _ = evaluate_method(
        found_kernel(), train, validation, test, FEATURES, TARGET, SETTINGS
    )
    pd.testing.assert_frame_equal(evaluated[0], again)


def test_learning_curve_goes_on_to_every_training_row_with_a_sparse_point():
    train, _, test = splits()
    settings = {
        **SETTINGS,
        "learning_curve": {"sizes": [10, 30], "seeds": 2, "sparse_sizes": [20, 90, 500]},
    }
    curve = learning_curve(found_kernel(), train, test, FEATURES, TARGET, settings)
    sparse = curve[curve["model_kind"] == "sparse"]
    # sparse sizes above the exact ones and below the rows, then every row; first seed only
    assert list(sparse["size"]) == [90, 120] and (sparse["seed"] == 0).all()
    assert (sparse["inducing"] == 16).all()
    assert list(curve.loc[curve["model_kind"] == "exact", "size"]) == [10, 10, 30, 30]
    full = curve.loc[curve["size"] == 120, "fraction_of_full"]
    assert full.iloc[0] == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ({"sparse": {"init": "kmeans"}}, "sparse.init"),
        ({"sparse": {"inducing": 0}}, "sparse.inducing"),
        ({"sparse": {"max_iter": -1}}, "sparse.max_iter"),
        ({"sparse": {"exact_row_limit": 1.5}}, "sparse.exact_row_limit"),
        ({"learning_curve": {"sparse_sizes": [1]}}, "learning_curve.sparse_sizes"),
    ],
)
def test_bad_sparse_settings_name_the_key(override, key):
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        resolve_settings(override)


def test_without_iterations_a_sparse_model_keeps_its_exact_start_and_its_input_scaling():
    train, validation, test = splits()
    settings = {**FAST_SETTINGS, "sparse": {**SPARSE, "max_iter": 0}}
    _, _, fitted = evaluate_method(
        found_kernel(), train, validation, test, FEATURES, TARGET, settings
    )
    for name in ("basic", "found", "final"):
        assert fitted["models"][name]["theta"] == fitted["models"][f"{name}_exact"]["theta"]
