"""The final model's kernel chosen along the search's path, and every score as deployed."""

import numpy as np
import pandas as pd
import pytest
from evaluate_splits import FAST_SETTINGS, FEATURES, TARGET, one_blas_thread, splits  # noqa: F401

from wheelgp.evaluate import evaluate_method, final_model_spec, resolve_settings
from wheelgp.evaluate.compare import simplest_not_beaten
from wheelgp.evaluate.evaluate import Deployment, search_path
from wheelgp.evaluate.models import design_matrix, evaluation_protocol
from wheelgp.gp.fit import fit_gp
from wheelgp.gp.runs import RowRuns
from wheelgp.kernels import parse_kernel

#: force_x = 2 sin(velocity_x) + gravity_x: a linear kernel on velocity_x alone misses both
POOR = "Constant * DotProduct(d0) + White"
GOOD = "Constant * RBF(ard) + White"


def kernel_json(poor_first=True):
    """A ``kernel.json`` whose search chose ``POOR`` after passing ``GOOD`` on its path."""
    record = {**parse_kernel(POOR).to_json(), "alpha": 1e-10, "input_transform": "standard"}
    record["path"] = [
        {**parse_kernel(GOOD).to_json(), "alpha": 1e-10},
        {**parse_kernel(POOR).to_json(), "alpha": 1e-10},
    ]
    return record


def evaluate(settings):
    train, validation, test = splits()
    return evaluate_method(kernel_json(), train, validation, test, FEATURES, TARGET, settings)


def test_search_path_lists_the_other_incumbents_with_their_jitter():
    path = search_path(kernel_json())
    assert [k["expression"] for k, _ in path] == [str(parse_kernel(GOOD))]
    assert [a for _, a in path] == [1e-10]
    assert search_path({**kernel_json(), "path": []}) == []
    assert search_path(parse_kernel(POOR).to_json()) == []


def test_the_final_model_takes_the_path_kernel_the_validation_rows_prefer():
    results, _, fitted = evaluate(FAST_SETTINGS)
    by_model = results.set_index("model")
    assert fitted["final_kernel"]["expression"] == str(parse_kernel(GOOD))
    assert "path" not in fitted["final_kernel"]
    assert fitted["structures"] == {
        "basic": "Constant × RBF + White",
        "found": str(parse_kernel(POOR)),
        "final": str(parse_kernel(GOOD)),
    }
    assert "RBF" in fitted["models"]["final"]["kernel"]
    assert by_model.loc["final", "rmse"] < 0.5 * by_model.loc["found", "rmse"]
    trace = pd.DataFrame(fitted["tuning"])
    # the passed-over kernel's row first, then the chosen kernel's fit options
    assert trace["kernel"].iloc[0] == str(parse_kernel(POOR))
    assert trace["chosen"].sum() == 1
    chosen = trace[trace["chosen"]].iloc[0]
    assert chosen["kernel"] == str(parse_kernel(GOOD))
    assert chosen["validation_rmse"] < trace["validation_rmse"].iloc[0]


def test_without_search_path_the_final_model_keeps_the_methods_kernel():
    settings = {**FAST_SETTINGS, "tuning": {**FAST_SETTINGS["tuning"], "search_path": False}}
    _, _, fitted = evaluate(settings)
    assert fitted["final_kernel"]["expression"] == str(parse_kernel(POOR))
    assert "RBF" not in fitted["models"]["final"]["kernel"]
    assert set(pd.DataFrame(fitted["tuning"])["kernel"]) == {fitted["tuning"][0]["kernel"]}


def test_the_learning_curve_refits_the_final_models_own_kernel():
    _, _, fitted = evaluate(FAST_SETTINGS)
    kernel, config, _ = final_model_spec(kernel_json(), fitted)
    assert "RBF" in str(kernel)
    assert len(kernel.theta) == len(fitted["models"]["final"]["theta"])


def test_search_path_must_be_a_boolean():
    with pytest.raises(ValueError, match="tuning.search_path"):
        resolve_settings({"tuning": {"search_path": "yes"}})


def test_above_the_row_limit_every_candidate_is_scored_as_the_sparse_model_it_becomes():
    settings = {**FAST_SETTINGS, "sparse": {"exact_row_limit": 100, "inducing": 16}}
    _, _, fitted = evaluate(settings)
    assert {row["scored_kind"] for row in fitted["tuning"]} == {"sparse"}
    _, _, exact = evaluate(FAST_SETTINGS)
    assert {row["scored_kind"] for row in exact["tuning"]} == {"exact"}


def test_a_deployment_refits_each_fit_once_and_is_the_fit_itself_below_the_limit():
    train, _, _ = splits()
    X, y = design_matrix(train, FEATURES, TARGET, "train")
    settings = resolve_settings(
        {"sparse": {"exact_row_limit": 100, "inducing": 16}, "noise": "run"}
    )
    runs = RowRuns.from_frame(train)
    protocol = evaluation_protocol(settings)
    fit = fit_gp(
        parse_kernel(GOOD).to_sklearn(3), X[:60], y[:60], protocol, runs=runs.take(slice(60))
    )
    deploy = Deployment(X, y, settings, runs=runs)
    sparse = deploy(fit)
    assert sparse.kind == "sparse" and sparse.n_train == len(y)
    assert deploy(fit) is sparse
    below = Deployment(X, y, resolve_settings({"sparse": {"exact_row_limit": None}}))
    assert below(fit) is fit
    assert np.isfinite(sparse.pipeline[-1].log_marginal_likelihood_value_)
    # the run term is carried from the exact start to its sparse refit
    assert fit.config.noise == "run" and fit.run_term_ is not None
    assert sparse.run_term_ is not None and sparse.new_run_variance > 0
    assert "run_term" in sparse.summary()


def test_prefer_simpler_must_be_a_boolean():
    with pytest.raises(ValueError, match="tuning.prefer_simpler"):
        resolve_settings({"tuning": {"prefer_simpler": 1}})


def _predictions(errors, std=1.0):
    """``(mean, std)`` whose errors against y = 0 are ``errors``."""
    return (np.asarray(errors, float), np.full(len(errors), std))


def test_the_simplest_option_wins_unless_the_lowest_beats_it_by_run():
    rng = np.random.default_rng(0)
    runs = np.repeat(np.arange(20), 30)
    y = np.zeros(len(runs))
    noise = rng.normal(size=len(y))
    # option 0: 9 hyperparameters; option 1: 4, as good up to the noise of the rows
    close = [_predictions(noise + 0.3 * rng.normal(size=len(y))), _predictions(noise)]
    index, beaten = simplest_not_beaten(0, close, [9, 4], y, runs, "rmse")
    assert (index, beaten) == (1, [False, False])
    # option 0 halves the error on every run: it beats option 1, which is not chosen
    far = [_predictions(0.5 * noise), _predictions(noise)]
    index, beaten = simplest_not_beaten(0, far, [9, 4], y, runs, "rmse")
    assert (index, beaten) == (0, [False, True])
    # a failed option is never chosen, however small
    index, _ = simplest_not_beaten(0, [far[0], None], [9, 4], y, runs, "rmse")
    assert index == 0


def test_correlated_rows_of_one_run_count_as_one_run():
    rng = np.random.default_rng(1)
    runs = np.repeat(np.arange(8), 200)
    y = np.zeros(len(runs))
    # the simple option is better on some runs and worse on others, by run-level factors
    # that every row of a run shares: worse on average, but by runs not beaten
    scale = np.array([0.7, 1.3, 0.8, 1.35, 0.75, 1.3, 0.85, 1.25])[runs]
    errors = rng.normal(size=len(y))
    best, simple = _predictions(errors), _predictions(scale * errors)
    _, by_row = simplest_not_beaten(0, [best, simple], [9, 4], y, None, "nlpd")
    _, by_run = simplest_not_beaten(0, [best, simple], [9, 4], y, runs, "nlpd")
    assert by_row == [False, True] and by_run == [False, False]
    # one validation run: no interval, so nothing is beaten and the simplest wins
    one_run = np.zeros(len(y), int)
    assert simplest_not_beaten(0, [best, simple], [9, 4], y, one_run, "nlpd") == (1, [False, False])


def test_the_final_model_drops_a_term_the_validation_runs_do_not_support():
    doubled = "Constant * RBF(ard) + Constant * RBF(ard) + White"
    record = {**parse_kernel(doubled).to_json(), "alpha": 1e-10, "input_transform": "standard"}
    record["path"] = [{**parse_kernel(GOOD).to_json(), "alpha": 1e-10}, dict(record)]
    train, validation, test = splits()
    _, _, fitted = evaluate_method(record, train, validation, test, FEATURES, TARGET, FAST_SETTINGS)
    assert fitted["final_kernel"]["expression"] == str(parse_kernel(GOOD))
    trace = pd.DataFrame(fitted["tuning"])
    kernels = trace.drop_duplicates("kernel").set_index("kernel")
    assert kernels.loc[str(parse_kernel(doubled)), "hyperparameters"] == 9
    assert kernels.loc[str(parse_kernel(GOOD)), "hyperparameters"] == 5
    assert not kernels["beaten_by_lowest"].any()
    lowest = {**FAST_SETTINGS, "tuning": {**FAST_SETTINGS["tuning"], "prefer_simpler": False}}
    _, _, plain = evaluate_method(record, train, validation, test, FEATURES, TARGET, lowest)
    rows = pd.DataFrame(plain["tuning"]).drop_duplicates("kernel")
    chosen = rows.loc[rows["validation_rmse"].idxmin(), "kernel"]
    assert plain["final_kernel"]["expression"] == chosen
    assert "beaten_by_lowest" not in rows
