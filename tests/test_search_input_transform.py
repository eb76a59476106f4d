"""The search's input transform (standard, rank_gauss, auto): recorded, applied, carried on."""

import json

import numpy as np
import pandas as pd
import pytest
from scipy import stats
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.preprocessing import QuantileTransformer, StandardScaler

from wheelgp.evaluate.evaluate import evaluate_method, fit_models
from wheelgp.evaluate.settings import resolve_settings
from wheelgp.kernels import KernelExpr
from wheelgp.search import KernelSearchRegressor, search, standardise_inputs, transform_inputs

FAST = {"n_jobs": 1, "max_iter": 60, "base_kernels": ["RBF", "DotProduct"]}


def skewed_data(n=120, n_val=60, target="wave", seed=0):
    """x = exp(2 z), z ~ N(0, 1): heavy-tailed input. ``wave``: y = sin(2 z) (smooth in the
    ranks, sharp in x near 0); ``linear``: y = x / 3 (linear in x, bent by ranks)."""
    rng = np.random.default_rng(seed)
    z = rng.normal(size=(n + n_val, 1))
    x = np.exp(2.0 * z)
    y = np.sin(2.0 * z[:, 0]) if target == "wave" else x[:, 0] / 3.0
    y = y + 0.05 * rng.normal(size=len(y))
    return x[:n], y[:n], x[n:], y[n:]


def test_rank_gauss_search_records_the_transform_and_fits_on_normal_scores():
    X, y, Xv, yv = skewed_data()
    result = search("forward_bic", X, y, Xv, yv, {**FAST, "input_transform": "rank_gauss"})
    assert result.info["input_transform"] == "rank_gauss"
    assert result.info["input_transform_probe"] is None
    assert isinstance(result.transformer, QuantileTransformer)
    Z = transform_inputs(X, result)
    # the training column through its own ranks: the normal scores, not a rescaled x
    assert abs(stats.skew(Z[:, 0])) < 0.2 and stats.skew(X[:, 0]) > 2
    assert stats.spearmanr(Z[:, 0], X[:, 0]).statistic == pytest.approx(1.0)
    inner = (Z[:, 0] > Z[:, 0].min()) & (Z[:, 0] < Z[:, 0].max())  # the ends map to +-5.2
    ranks = stats.rankdata(X[inner, 0]) / (inner.sum() + 1)
    assert np.corrcoef(Z[inner, 0], stats.norm.ppf(ranks))[0, 1] > 0.99
    # the traced likelihood is the one of the chosen kernel on those scores
    row = result.trace[result.trace["chosen"]].iloc[0]
    kernel = KernelExpr.from_json(json.loads(row["kernel_json"])).to_sklearn()
    ref = GaussianProcessRegressor(kernel, alpha=row["alpha"], normalize_y=True, optimizer=None)
    ref.fit(Z, y)
    assert row["log_marginal_likelihood"] == pytest.approx(ref.log_marginal_likelihood_value_)
    with pytest.raises(ValueError, match="transform_inputs"):
        standardise_inputs(X, result.info)


def test_standard_search_keeps_the_thesis_standardisation():
    X, y, Xv, yv = skewed_data()
    result = search("forward_bic", X, y, Xv, yv, {**FAST, "input_transform": "standard"})
    assert result.info["input_transform"] == "standard"
    expected = StandardScaler().fit(X).transform(X)
    np.testing.assert_allclose(transform_inputs(X, result), expected)
    np.testing.assert_allclose(standardise_inputs(X, result.info), expected)


@pytest.mark.parametrize(("target", "winner"), [("wave", "rank_gauss"), ("linear", "standard")])
def test_auto_picks_the_transform_whose_probe_predicts_validation_best(target, winner):
    X, y, Xv, yv = skewed_data(target=target)
    result = search("forward_bic", X, y, Xv, yv, {**FAST, "input_transform": "auto"})
    probe = result.info["input_transform_probe"]
    assert set(probe) == {"standard", "rank_gauss"}
    assert all(p["status"] == "ok" for p in probe.values())
    assert result.info["input_transform"] == winner
    assert probe[winner]["val_nlpd"] < min(p["val_nlpd"] for t, p in probe.items() if t != winner)
    assert result.info["settings"]["input_transform"] == "auto"
    # the search itself ran under the winner (same trace as asking for it directly)
    direct = search("forward_bic", X, y, Xv, yv, {**FAST, "input_transform": winner})
    pd.testing.assert_frame_equal(
        result.trace.drop(columns="fit_seconds"), direct.trace.drop(columns="fit_seconds")
    )


def test_an_unknown_input_transform_is_an_error_naming_the_setting():
    X, y, Xv, yv = skewed_data()
    with pytest.raises(ValueError, match="input_transform"):
        search("forward_bic", X, y, Xv, yv, {**FAST, "input_transform": "quantile"})


def test_the_estimator_predicts_through_the_search_transform():
    X, y, Xv, yv = skewed_data()
    settings = {**FAST, "input_transform": "rank_gauss"}
    model = KernelSearchRegressor("forward_bic", settings, refit=False).fit(X, y, Xv, yv)
    Z = model.search_result_.transformer.transform(Xv)
    np.testing.assert_allclose(model.predict(Xv), model.gpr_.predict(Z))
    assert np.sqrt(np.mean((model.predict(Xv) - yv) ** 2)) < 0.3


@pytest.mark.slow
def test_evaluation_fits_the_found_model_under_the_search_transform():
    X, y, Xv, yv = skewed_data()
    result = search("forward_bic", X, y, Xv, yv, {**FAST, "input_transform": "rank_gauss"})
    settings = resolve_settings({"tuning": {"n_restarts": [0], "noise_floor": [None]}})
    models, trace = fit_models(
        result.kernel, X, y, Xv, yv, settings, 0, result.info["chosen_alpha"], "rank_gauss"
    )
    assert isinstance(models["found"].pipeline[0], QuantileTransformer)
    assert models["found"].config.input_scaling == "rank_gauss"
    assert isinstance(models["basic"].pipeline[0], StandardScaler)
    # the tuning starts from the found model's protocol and still tries the standard scaling
    assert list(trace["input_scaling"]) == ["rank_gauss", "standard"]


@pytest.mark.slow
def test_evaluate_method_records_the_search_transform():
    X, y, Xv, yv = skewed_data()
    frames = [
        pd.DataFrame({"x": a[:, 0], "y": b}) for a, b in ((X, y), (Xv, yv), (Xv[:20], yv[:20]))
    ]
    result = search("forward_bic", X, y, Xv, yv, {**FAST, "input_transform": "rank_gauss"})
    settings = {"tuning": {"n_restarts": [0], "noise_floor": [None]}}
    _, _, fitted = evaluate_method(
        result.kernel, *frames, ["x"], "y", settings, input_scaling="rank_gauss"
    )
    assert fitted["search_input_transform"] == "rank_gauss"
    assert fitted["models"]["found"]["config"]["input_scaling"] == "rank_gauss"
    assert fitted["models"]["basic"]["config"]["input_scaling"] == "standard"
