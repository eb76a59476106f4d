"""The final model's kernel chosen along the search's path, and every score as deployed."""

import numpy as np
import pandas as pd
import pytest
from evaluate_splits import FAST_SETTINGS, FEATURES, TARGET, one_blas_thread, splits  # noqa: F401

from wheelgp.evaluate import evaluate_method, final_model_spec, resolve_settings
from wheelgp.evaluate.compare import choose_on_validation, simplest_not_beaten
from wheelgp.evaluate.evaluate import Deployment, search_path
from wheelgp.evaluate.metrics import nlpd, rmse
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


def test_one_rule_scores_the_options_and_keeps_the_first_of_ties():
    rng = np.random.default_rng(2)
    runs = np.repeat(np.arange(10), 20)
    y = rng.normal(size=len(runs))
    noise = rng.normal(size=len(y))
    same = _predictions(y + 0.5 * noise)
    # a tie in the criterion goes to the first option; a failed option scores NaN
    index, rows = choose_on_validation([same, same, None], [5, 5, 3], y, runs, prefer_simpler=False)
    assert index == 0 and "beaten_by_lowest" not in rows[0]
    assert rows[0]["validation_rmse"] == pytest.approx(rmse(y, same[0]))
    assert rows[0]["validation_nlpd"] == pytest.approx(nlpd(y, *same))
    assert np.isnan(rows[2]["validation_rmse"]) and np.isnan(rows[2]["validation_nlpd"])
    # every option failed: the first (the caller's own kernel) is kept
    assert choose_on_validation([None, None], [5, 3], y, runs)[0] == 0
    # the criterion decides: option 1 has the lower RMSE, option 0 the lower NLPD
    sharp, wide = (y + 0.5 * noise, np.full(len(y), 0.5)), (y + 0.45 * noise, np.full(len(y), 3.0))
    both = [sharp, wide]
    assert choose_on_validation(both, [5, 5], y, runs, "validation_rmse", False)[0] == 1
    assert choose_on_validation(both, [5, 5], y, runs, "validation_nlpd", False)[0] == 0
    # prefer_simpler: the lowest is kept only where it beats the simpler option
    index, rows = choose_on_validation(both, [9, 5], y, runs, "validation_nlpd", True)
    assert index == 0 and [r["beaten_by_lowest"] for r in rows] == [False, True]
    close = [_predictions(y + 0.5 * noise), _predictions(y + 0.5 * noise + 0.05 * noise**2)]
    index, rows = choose_on_validation(close, [9, 5], y, runs, "validation_rmse", True)
    assert index == 1 and not any(r["beaten_by_lowest"] for r in rows)
    with pytest.raises(ValueError, match="criterion"):
        choose_on_validation(both, [5, 5], y, runs, "aic")


#: Three path kernels on two inputs of different sizes (3, 6 and 4 hyperparameters).
PATH = (
    "Constant * RBF(d0) + White",
    "Constant * RBF(d0) + Constant * Periodic(d1) + White",
    "Constant * RBF(d0) * DotProduct(d1) + White",
)


class _Canned:
    """A regressor whose validation prediction is given: the estimator's path fits."""

    def __init__(self, expr, canned):
        self.kernel = expr.to_sklearn()
        self.prediction = canned[str(expr.unfitted())]

    def fit(self, X, y):
        return self

    def predict(self, X, return_std=False):
        if self.prediction is None:  # a failed fit
            raise np.linalg.LinAlgError("not positive definite")
        return self.prediction


def _estimator_choice(monkeypatch, predictions, y, runs, prefer_simpler):
    """The index ``KernelSearchRegressor``'s path choice takes on ``predictions``."""
    import json
    from types import SimpleNamespace

    import wheelgp.search.api as api
    from wheelgp.search import KernelSearchRegressor

    exprs = [parse_kernel(k) for k in PATH]
    canned = {str(e.unfitted()): p for e, p in zip(exprs, predictions, strict=True)}
    monkeypatch.setattr(
        KernelSearchRegressor, "_gp", staticmethod(lambda e, a, refit: _Canned(e, canned))
    )
    monkeypatch.setattr(api, "transform_inputs", lambda X, result: X)
    trace = pd.DataFrame(
        {"kernel_json": [json.dumps(e.to_json()) for e in exprs], "alpha": 1e-10},
        index=[7, 3, 5],
    )
    model = KernelSearchRegressor(prefer_simpler=prefer_simpler)
    X = np.zeros((len(y), 2))
    parts = [(X, y, X, np.arange(len(y)))]  # one held-out share
    path = model._path_scores([7, 3, 5], SimpleNamespace(trace=trace), parts, y, runs)
    assert path["hyperparameters"].tolist() == [3, 6, 4]
    assert path["candidate"].tolist() == [7, 3, 5] and path["chosen"].sum() == 1
    return int(np.flatnonzero(path["chosen"])[0])


def _pipeline_choice(monkeypatch, predictions, y, runs, prefer_simpler):
    """The index the pipeline's ``choose_kernel`` takes on ``predictions``."""
    from types import SimpleNamespace

    import wheelgp.evaluate.evaluate as evaluate_module

    settings = resolve_settings(
        {"criterion": "validation_nlpd", "tuning": {"prefer_simpler": prefer_simpler}}
    )
    fits = [SimpleNamespace(status="ok", kind="exact", option=i) for i in range(len(PATH))]
    options = [(parse_kernel(k).to_sklearn(), None, f, k) for k, f in zip(PATH, fits, strict=True)]
    monkeypatch.setattr(
        evaluate_module, "validation_prediction", lambda model, X, s: predictions[model.option]
    )
    X = np.zeros((len(y), 2))
    protocol = evaluation_protocol(settings)
    index, fit, rows = evaluate_module.choose_kernel(
        options, X, y, X, y, settings, 0, protocol, None, runs
    )
    assert fit is fits[index] and [r["hyperparameters"] for r in rows] == [3, 6, 4]
    return index


def test_the_estimator_and_the_pipeline_choose_the_same_option(monkeypatch):
    rng = np.random.default_rng(3)
    runs = np.repeat(np.arange(12), 15)
    y = rng.normal(size=len(runs))
    chosen = set()
    for scenario in range(12):
        scales = rng.uniform(0.2, 1.0, size=len(PATH)) * rng.choice([0.3, 1.0, 3.0])
        predictions = [
            (y + s * rng.normal(size=len(y)), np.full(len(y), rng.uniform(0.3, 1.5)))
            for s in scales
        ]
        if scenario % 4 == 3:
            predictions[scenario % 3] = None  # a failed fit
        for prefer_simpler in (True, False):
            ours = _estimator_choice(monkeypatch, predictions, y, runs, prefer_simpler)
            pipeline = _pipeline_choice(monkeypatch, predictions, y, runs, prefer_simpler)
            rule = choose_on_validation(
                predictions, [3, 6, 4], y, runs, "validation_nlpd", prefer_simpler
            )[0]
            assert ours == pipeline == rule
            chosen.add((prefer_simpler, ours))
    # the scenarios reach different choices under both switches
    assert len({i for p, i in chosen if p}) > 1 and len({i for p, i in chosen if not p}) > 1
    # errors that every row of a run shares: by rows the simplest option is beaten,
    # by runs it is not, so both callers must pass the runs on
    rng = np.random.default_rng(0)
    y, errors = rng.normal(size=len(runs)), rng.normal(size=len(runs))
    scale, std = np.tile([0.6, 1.6], 6)[runs], np.full(len(runs), 0.5)
    predictions = [(y + 0.5 * scale * errors, std), (y + 0.5 * errors, std), None]
    by_row = choose_on_validation(predictions, [3, 6, 4], y, None, "validation_nlpd")[0]
    assert by_row == 1
    assert _estimator_choice(monkeypatch, predictions, y, runs, True) == 0
    assert _pipeline_choice(monkeypatch, predictions, y, runs, True) == 0
