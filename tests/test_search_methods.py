"""Search methods: settings, trace, determinism, failures, and each method's rule."""

import json

import numpy as np
import pandas as pd
import pytest
from sklearn.gaussian_process import GaussianProcessRegressor

from wheelgp.kernels import Base, KernelExpr, parse_kernel
from wheelgp.kernels.functions import kernel_function
from wheelgp.search import DEFAULT_SETTINGS, METHODS, candidates, runner, search, standardise_inputs
from wheelgp.search.halving import halving_criterion
from wheelgp.search.pc_compare import score_kernel_function, standardised_components

# the standard transform: these tests build targets from standardised inputs
FAST = {"max_iter": 60, "input_transform": "standard"}


def linear_data(n=60, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, size=(n + 30, 1))
    y = 3.0 + 2.0 * X[:, 0] + 0.1 * rng.normal(size=n + 30)
    return X[:n], y[:n], X[n:], y[n:]


def test_methods_include_the_thesis_and_future_work():
    for name in [
        "halving",
        "pc_compare",
        "greedy_bic",
        "greedy_aic",
        "forward_bic",
        "subset_bic",
        "compositional",
    ]:
        assert name in METHODS


def test_every_method_lists_the_common_settings():
    for method in METHODS:
        for key in ["subsample", "n_jobs", "restarts", "base_kernels", "max_iter", "jitter"]:
            assert key in DEFAULT_SETTINGS[method], (method, key)


def test_unknown_setting_is_an_error_naming_key_and_method():
    X, y, Xv, yv = linear_data()
    with pytest.raises(ValueError, match=r"'greedy_bic'.*'max_dpeth'"):
        search("greedy_bic", X, y, Xv, yv, {"max_dpeth": 3})


def test_unknown_method_is_an_error_listing_the_methods():
    X, y, Xv, yv = linear_data()
    with pytest.raises(ValueError, match="compositional"):
        search("beam", X, y, Xv, yv)


def test_search_runs_on_a_seeded_subsample_recorded_in_info_and_trace():
    X, y, Xv, yv = linear_data(n=80)
    result = search("pc_compare", X, y, Xv, yv, {**FAST, "subsample": 50}, random_state=3)
    assert result.info["n_train_used"] == 50
    assert result.info["n_train_given"] == 80
    assert result.info["subsample_seed"] == 3
    fitted = result.trace[result.trace["status"] == "ok"]
    assert (fitted["n_train"] == 50).all()


def test_trace_has_the_documented_columns_and_one_chosen_row():
    X, y, Xv, yv = linear_data()
    settings = {**FAST, "base_kernels": ["RBF", "DotProduct"]}
    result = search("forward_bic", X, y, Xv, yv, settings)
    for column in runner.TRACE_COLUMNS:
        assert column in result.trace.columns
    assert result.trace.columns[-1] == "fit_seconds"
    assert result.trace["chosen"].sum() == 1
    chosen = result.trace[result.trace["chosen"]].iloc[0]
    assert chosen["expression"] == str(result.kernel)
    assert KernelExpr.from_json(json.loads(chosen["kernel_json"])).params_equal(result.kernel)


def test_same_inputs_and_seed_give_the_same_trace_and_kernel():
    X, y, Xv, yv = linear_data()
    settings = {**FAST, "base_kernels": ["RBF", "Periodic", "DotProduct"], "restarts": 1}
    a = search("greedy_bic", X, y, Xv, yv, settings, random_state=5)
    b = search("greedy_bic", X, y, Xv, yv, settings, random_state=5)
    pd.testing.assert_frame_equal(
        a.trace.drop(columns="fit_seconds"), b.trace.drop(columns="fit_seconds")
    )
    assert a.kernel.params_equal(b.kernel, rtol=0)


@pytest.mark.slow
def test_parallel_workers_give_the_serial_trace():
    X, y, Xv, yv = linear_data()
    settings = {**FAST, "base_kernels": ["RBF", "DotProduct", "Constant"]}
    serial = search("forward_bic", X, y, Xv, yv, {**settings, "n_jobs": 1})
    parallel = search("forward_bic", X, y, Xv, yv, {**settings, "n_jobs": 2})
    pd.testing.assert_frame_equal(
        serial.trace.drop(columns="fit_seconds"), parallel.trace.drop(columns="fit_seconds")
    )


def test_bic_and_aic_in_the_trace_follow_the_formulas_on_sklearn_likelihood():
    X, y, Xv, yv = linear_data()
    result = search("forward_bic", X, y, Xv, yv, {**FAST, "base_kernels": ["RBF", "DotProduct"]})
    row = result.trace[result.trace["chosen"]].iloc[0]
    kernel = KernelExpr.from_json(json.loads(row["kernel_json"])).to_sklearn()
    ref = GaussianProcessRegressor(kernel, alpha=row["alpha"], normalize_y=True, optimizer=None)
    ref.fit(standardise_inputs(X, result.info), y)
    lml, k, n = ref.log_marginal_likelihood_value_, ref.kernel_.n_dims, len(y)
    assert row["log_marginal_likelihood"] == pytest.approx(lml, rel=1e-9)
    assert row["n_hyperparameters"] == k
    assert row["bic"] == pytest.approx(-2 * lml + k * np.log(n), rel=1e-9)
    assert row["aic"] == pytest.approx(-2 * lml + 2 * k, rel=1e-9)


class _FailsOnDotProduct(candidates.FastGaussianProcessRegressor):
    """A regressor whose fit fails numerically for DotProduct kernels below alpha 1e-3."""

    fail_below = np.inf

    def fit(self, X, y):
        if "DotProduct" in repr(self.kernel) and self.alpha < self.fail_below:
            raise np.linalg.LinAlgError("K is not positive definite (test)")
        return super().fit(X, y)


def test_numerically_failing_candidate_is_recorded_and_the_search_goes_on(monkeypatch):
    monkeypatch.setattr(candidates, "FastGaussianProcessRegressor", _FailsOnDotProduct)
    X, y, Xv, yv = linear_data()
    result = search("halving", X, y, Xv, yv, {**FAST, "base_kernels": ["RBF", "DotProduct"]})
    failed = result.trace[result.trace["expression"] == "Constant × DotProduct + White"].iloc[0]
    assert failed["status"] == "failed"
    assert "alpha=0.001" in failed["message"]  # every jitter was tried
    assert str(result.kernel) == "Constant × RBF + White"


def test_larger_jitter_rescues_a_failing_fit(monkeypatch):
    monkeypatch.setattr(_FailsOnDotProduct, "fail_below", 1e-6)
    monkeypatch.setattr(candidates, "FastGaussianProcessRegressor", _FailsOnDotProduct)
    X, y, Xv, yv = linear_data()
    result = search("halving", X, y, Xv, yv, {**FAST, "base_kernels": ["DotProduct"]})
    row = result.trace.iloc[0]
    assert row["status"] == "ok" and row["alpha"] == 1e-6


# --------------------------------------------------------------------------- halving
def test_halving_criterion_accepts_a_half_score_inside_the_interval():
    residuals = np.random.default_rng(0).normal(scale=2.0, size=400)
    full_rmse = np.sqrt(np.mean(residuals**2))
    valid, low, high = halving_criterion(residuals, full_rmse * 1.01, 0.8, 500)
    assert valid and low < full_rmse < high


def test_halving_criterion_rejects_a_half_score_outside_the_interval():
    residuals = np.random.default_rng(0).normal(scale=2.0, size=400)
    full_rmse = np.sqrt(np.mean(residuals**2))
    valid, low, high = halving_criterion(residuals, full_rmse * 1.3, 0.8, 500)
    assert not valid and high < full_rmse * 1.3


def test_halving_says_when_it_falls_back_to_the_best_validation_score():
    X, y, Xv, yv = linear_data()
    settings = {**FAST, "base_kernels": ["RBF", "Constant"], "confidence": 1e-6}
    result = search("halving", X, y, Xv, yv, settings)
    assert not result.trace["valid"].any()
    assert "no candidate" in result.info["fallback"]
    best = result.trace.loc[result.trace["val_rmse"].idxmin(), "expression"]
    assert str(result.kernel) == best


def test_halving_fits_the_half_model_on_half_the_rows():
    X, y, Xv, yv = linear_data(n=60)
    result = search("halving", X, y, Xv, yv, {**FAST, "base_kernels": ["DotProduct"]})
    row = result.trace.iloc[0]
    assert row["n_train_half"] == 30
    assert row["half_val_rmse"] != row["val_rmse"]


# --------------------------------------------------------------------------- pc_compare
def test_own_kernel_functions_are_not_degenerate_at_zero():
    x = np.linspace(-2, 2, 9)
    np.testing.assert_allclose(kernel_function("DotProduct")(x), x)
    np.testing.assert_allclose(kernel_function("RBF")(x), np.exp(-0.5 * x**2))
    assert np.all(kernel_function("Constant")(x) == 1.0)
    assert np.all(kernel_function("White")(x) == 0.0)


def test_affine_comparison_scores_a_constant_function_as_the_baseline():
    y = np.random.default_rng(0).normal(size=50)
    y = (y - y.mean()) / y.std()
    assert score_kernel_function(np.ones(50), y) == pytest.approx(1.0)
    assert score_kernel_function(3 * y + 1, y) == pytest.approx(0.0, abs=1e-12)


def test_the_raw_comparison_is_the_thesis_literal_difference_without_an_affine_map():
    y = np.linspace(-1.0, 1.0, 50)
    assert score_kernel_function(y, y, "raw") == pytest.approx(0.0, abs=1e-12)
    # a scaled copy matches affinely but not as is: RMSE of 2y + 1
    raw = score_kernel_function(3 * y + 1, y, "raw")
    assert raw == pytest.approx(float(np.sqrt(np.mean((2 * y + 1) ** 2))))
    with pytest.raises(ValueError, match="'comparison'"):
        score_kernel_function(y, y, "scaled")


def test_pc_compare_picks_the_kernel_whose_function_matches_the_target():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(200, 3))
    Xs = (X[:150] - X[:150].mean(axis=0)) / X[:150].std(axis=0)
    Z, _ = standardised_components(Xs, 0.3)
    y = np.exp(-0.5 * Z[:, 0] ** 2)  # the RBF function of the first component
    result = search(
        "pc_compare", X[:150], y, X[150:], np.zeros(50), {**FAST, "variance_threshold": 0.3}
    )
    scores = result.trace[result.trace["pc"] == 1].set_index("kernel_function")["pc_rmse"]
    assert scores.idxmin() == "RBF" and scores.min() < 1e-9
    assert str(result.kernel) == "Constant × RBF + White"


def test_pc_compare_falls_back_to_a_winner_alone_when_the_combined_kernel_fails(monkeypatch):
    rng = np.random.default_rng(1)
    X = rng.normal(size=(120, 3))
    Xs = (X[:90] - X[:90].mean(axis=0)) / X[:90].std(axis=0)
    Z, _ = standardised_components(Xs, 0.9)
    y = np.exp(-0.5 * Z[:, 0] ** 2) + Z[:, 1]  # RBF of PC1, linear in PC2: two winners
    original = runner.fit_candidate

    def fail_sums(expr, *args, **kwargs):
        result = original(expr, *args, **kwargs)
        if str(expr).count("×") > 1:  # a sum of two scaled terms: the combined kernel
            result.row["status"] = "failed"
        return result

    monkeypatch.setattr(runner, "fit_candidate", fail_sums)
    result = search(
        "pc_compare", X[:90], y, X[90:], np.zeros(30), {**FAST, "variance_threshold": 0.9}
    )
    assert result.kernel is not None and str(result.kernel).count("×") == 1
    assert result.info["fallback"].startswith("the combined kernel failed to fit")


# --------------------------------------------------------------------------- greedy
def test_backward_greedy_removes_the_terms_a_linear_target_does_not_need():
    X, y, Xv, yv = linear_data(n=80)
    settings = {**FAST, "base_kernels": ["RBF", "Periodic", "DotProduct"]}
    result = search("greedy_bic", X, y, Xv, yv, settings)
    assert result.trace["step"].max() >= 2  # at least two removals were accepted
    assert str(result.kernel) == "Constant × DotProduct + White"


def test_forward_greedy_adds_only_what_lowers_bic():
    X, y, Xv, yv = linear_data(n=80)
    settings = {**FAST, "base_kernels": ["RBF", "Periodic", "DotProduct"]}
    result = search("forward_bic", X, y, Xv, yv, settings)
    assert result.trace.iloc[0]["expression"] == "White"
    assert str(result.kernel) == "Constant × DotProduct + White"


def test_subset_greedy_tries_removing_two_summands_at_once():
    X, y, Xv, yv = linear_data(n=50)
    settings = {**FAST, "base_kernels": ["RBF", "Periodic", "DotProduct"], "max_rounds": 1}
    result = search("subset_bic", X, y, Xv, yv, settings)
    removed = result.trace["removed"].dropna()
    assert len(removed) == 3 + 3
    assert any(" + " in r for r in removed)


def test_greedy_aic_ranks_by_aic():
    X, y, Xv, yv = linear_data(n=50)
    result = search("greedy_aic", X, y, Xv, yv, {**FAST, "base_kernels": ["RBF", "DotProduct"]})
    assert result.info["criterion"] == "aic"
    ok = result.trace[result.trace["status"] == "ok"]
    assert result.trace[result.trace["chosen"]]["aic"].iloc[0] == ok["aic"].min()


def test_start_model_is_the_sum_of_all_base_kernels_plus_white():
    X, y, Xv, yv = linear_data(n=40)
    settings = {**FAST, "base_kernels": ["RBF", "DotProduct", "Constant"], "max_rounds": 0}
    result = search("greedy_bic", X, y, Xv, yv, settings)
    start = parse_kernel(result.trace.iloc[0]["expression"])
    assert start == parse_kernel("Constant * RBF + Constant * DotProduct + Constant + White")


def test_compositional_grammar_offers_ard_atoms_only_when_asked():
    from wheelgp.search.compositional import expansions

    start = parse_kernel("Constant × RBF(d0) + White")
    plain = {e.key for e in expansions(start, ["RBF"], [0, 1])}
    with_ard = {e.key for e in expansions(start, ["RBF"], [0, 1], ard_bases=["RBF"])}
    assert not any("(ard)" in e for e in plain)
    assert parse_kernel("Constant × RBF(d0) + Constant × RBF(ard) + White").key in with_ard
    assert parse_kernel("Constant × RBF(d0) × RBF(ard) + White").key in with_ard
    assert plain < with_ard


def test_compositional_grammar_replaces_an_ard_kernel_by_the_same_family_on_one_input():
    from wheelgp.search.compositional import expansions

    start = parse_kernel("Constant × RBF(ard) × DotProduct(d1) + White")
    keys = {e.key for e in expansions(start, ["RBF", "DotProduct"], [0, 1], ["RBF", "Matern52"])}
    assert parse_kernel("Constant × RBF(d0) × DotProduct(d1) + White").key in keys
    assert parse_kernel("Constant × Matern52(ard) × DotProduct(d1) + White").key in keys


def test_compositional_grammar_offers_linear_on_all_inputs_and_trades_it_for_one_input():
    from wheelgp.search.compositional import atoms, expansions

    assert Base("DotProduct", None) in atoms(["RBF"], [0, 1], (), 2, ["DotProduct"])
    # on one input the all-input atom is the one-input atom again
    assert Base("DotProduct", None) not in atoms(["RBF"], [0], (), 1, ["DotProduct"])
    start = parse_kernel("Constant × DotProduct + White")
    keys = {e.key for e in expansions(start, ["DotProduct"], [0, 1], (), 2, ["DotProduct"])}
    assert parse_kernel("Constant × DotProduct(d1) + White").key in keys
    back = expansions(parse_kernel("Constant × DotProduct(d1) + White"), ["DotProduct"], [0, 1])
    assert parse_kernel("Constant × DotProduct + White").key not in {e.key for e in back}
    back = expansions(
        parse_kernel("Constant × DotProduct(d1) + White"),
        ["DotProduct"],
        [0, 1],
        (),
        2,
        ["DotProduct"],
    )
    assert parse_kernel("Constant × DotProduct + White").key in {e.key for e in back}


def test_compositional_rejects_an_invalid_all_input_base():
    X, y, Xv, yv = linear_data(n=30)
    X, Xv = np.column_stack([X, X[:, ::-1]]), np.column_stack([Xv, Xv[:, ::-1]])
    with pytest.raises(ValueError, match="all_input_bases.*Periodic"):
        search("compositional", X, y, Xv, yv, {"all_input_bases": ["Periodic"], "n_jobs": 1})


def test_compositional_grammar_acts_on_every_subexpression():
    from wheelgp.search.compositional import expansions

    start = parse_kernel("Constant × RBF(d0) × Periodic(d0) + Constant × DotProduct(d0) + White")
    keys = {e.key for e in expansions(start, ["RBF", "Periodic", "DotProduct"], [0])}
    inside = "Constant × RBF(d0) × (Periodic(d0) + Constant × DotProduct(d0))"
    for text in [
        # S → S + B at the root, and inside a product (F × S → F × (S + C·B))
        "Constant × RBF(d0) × Periodic(d0) + Constant × DotProduct(d0) + Constant × RBF(d0)",
        inside + " + Constant × DotProduct(d0)",
        # S → S × B on one summand, and on the whole sum
        "Constant × RBF(d0) × Periodic(d0) + Constant × DotProduct(d0) × Periodic(d0)",
        "(Constant × RBF(d0) × Periodic(d0) + Constant × DotProduct(d0)) × DotProduct(d0)",
        # B → B' on a factor of a product
        "Constant × RBF(d0) × DotProduct(d0) + Constant × DotProduct(d0)",
    ]:
        assert parse_kernel(text + " + White").key in keys, text


def test_compositional_budget_caps_the_candidates_and_the_trace_has_both_criteria():
    rng = np.random.default_rng(0)
    X = rng.uniform(-2, 2, size=(50, 1))
    y = np.sin(3 * X[:, 0]) + 0.1 * rng.normal(size=50)
    settings = {"n_jobs": 1, "max_candidates": 6, "max_iter": 30, "beam": 2}
    result = search("compositional", X[:40], y[:40], X[40:], y[40:], settings)
    screened = result.trace[result.trace["stage"] == "screen"]
    assert len(screened) == 6
    assert result.info["n_expansions_fitted"] == 6
    assert np.isfinite(result.trace["val_nlpd"]).all() and np.isfinite(result.trace["bic"]).all()


@pytest.mark.slow
def test_compositional_records_its_path_of_incumbents_for_the_final_model():
    from wheelgp.search import kernel_record

    rng = np.random.default_rng(2)
    X = rng.uniform(-2, 2, size=(70, 1))
    y = np.sin(3 * X[:, 0]) + 0.5 * X[:, 0] + 0.1 * rng.normal(size=70)
    settings = {"n_jobs": 1, "max_candidates": 20, "max_iter": 30, "beam": 2, "restarts": 0}
    groups = np.repeat(np.arange(3), 10)
    result = search("compositional", X[:40], y[:40], X[40:], y[40:], settings, groups_val=groups)
    assert result.info["n_val_groups"] == 3
    record = kernel_record(result)
    path = record["path"]
    assert len(path) == len(result.info["path_candidates"]) >= 1
    assert path[-1]["expression"] == record["expression"] == str(result.kernel)
    # each depth's incumbent, ever better by the criterion, each with its own jitter
    bics = [result.trace.loc[c, "bic"] for c in result.info["path_candidates"]]
    assert bics == sorted(bics, reverse=True)
    assert all(entry["alpha"] > 0 for entry in path)
    with pytest.raises(ValueError, match="val_groups has 29 labels for 30 rows"):
        search("compositional", X[:40], y[:40], X[40:], y[40:], settings, groups_val=groups[:-1])
    # the thesis methods record no path
    assert "path" not in kernel_record(search("greedy_bic", X[:40], y[:40], X[40:], y[40:], FAST))


@pytest.mark.slow
def test_on_several_inputs_the_path_starts_with_the_ard_atoms():
    from wheelgp.search import kernel_record

    rng = np.random.default_rng(3)
    X = rng.uniform(-2, 2, size=(70, 3))
    y = np.sin(2 * X[:, 0]) + 0.5 * X[:, 1] + 0.1 * rng.normal(size=70)
    settings = {"n_jobs": 1, "max_candidates": 30, "max_iter": 30, "beam": 2, "restarts": 0}
    result = search("compositional", X[:50], y[:50], X[50:], y[50:], settings)
    path = [entry["expression"] for entry in kernel_record(result)["path"]]
    atoms = ["Constant × Matern52(ard) + White", "Constant × RBF(ard) + White"]
    # both ARD atoms, each once (one of them may be the depth-1 incumbent), ahead of
    # every deeper incumbent; the found kernel last
    assert sorted(path[:2]) == atoms and len(set(path)) == len(path) > 2
    assert path[-1] == str(result.kernel)


def test_compositional_with_ard_atom_runs_and_records_it():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(80, 3))
    y = np.sin(X[:, 0]) + 0.5 * X[:, 1] ** 2 + 0.05 * rng.normal(size=80)
    result = search(
        "compositional",
        X[:60],
        y[:60],
        X[60:],
        y[60:],
        settings={"ard_bases": ["RBF"], "max_depth": 1, "n_jobs": 1, "subsample": 60},
    )
    assert "Constant × RBF(ard) + White" in set(result.trace["expression"])


def failing_fits(monkeypatch, keep=()):
    """Make every candidate fit fail, except the expressions in ``keep``."""
    real = runner.fit_candidate

    def fit(expr, *args, **kwargs):
        result = real(expr, *args, **kwargs)
        if str(expr) not in keep:
            result.row.update(status="failed", message="forced failure", val_rmse=np.nan)
            result.row.update(log_marginal_likelihood=np.nan, bic=np.nan, aic=np.nan)
        return result

    monkeypatch.setattr(runner, "fit_candidate", fit)


@pytest.mark.parametrize("method", ["pc_compare", "greedy_bic", "halving"])
def test_a_search_whose_candidates_all_fail_falls_back_to_the_basic_kernel(monkeypatch, method):
    from wheelgp.search.api import BASIC_KERNEL

    failing_fits(monkeypatch, keep={str(BASIC_KERNEL.canonical())})
    X, y, Xv, yv = linear_data()
    result = search(method, X, y, Xv, yv, {**FAST, "base_kernels": ["DotProduct", "Matern52"]})
    assert result.info["fell_back"] is True
    assert "chose the basic kernel" in result.info["fallback"]
    chosen = result.trace[result.trace["chosen"]]
    assert len(chosen) == 1 and chosen.iloc[0]["status"] == "ok"
    assert str(result.kernel.unfitted()) == str(BASIC_KERNEL.canonical().unfitted())
    assert result.info["chosen_val_rmse"] < np.std(yv)  # a fitted kernel, not a placeholder


def test_a_search_where_even_the_basic_kernel_fails_still_returns_it(monkeypatch):
    from wheelgp.search.api import BASIC_KERNEL

    failing_fits(monkeypatch)
    X, y, Xv, yv = linear_data()
    result = search("pc_compare", X, y, Xv, yv, FAST)
    assert result.info["fell_back"] is True
    assert "did not fit either" in result.info["fallback"]
    assert str(result.kernel) == str(BASIC_KERNEL.canonical())


def test_a_search_that_chooses_marks_no_fallback():
    X, y, Xv, yv = linear_data()
    result = search("pc_compare", X, y, Xv, yv, FAST)
    assert result.info["fell_back"] is False


def _fit_with_lpd(lpd, candidate=0, bic=None):
    row = {"candidate": candidate, "status": "ok"}
    if bic is not None:
        row["bic"] = bic
    return candidates.FitResult(
        parse_kernel("Constant * RBF + White"), row, extra={"val_lpd": np.asarray(lpd, dtype=float)}
    )


def test_validation_veto_weighs_a_few_very_bad_rows_against_the_bic_gain():
    from wheelgp.search.compositional import worse_on_validation

    base = np.random.default_rng(1).normal(size=28)
    tail = base.copy()
    tail[:2] -= 15.0  # two validation rows predicted very badly: 30 nats in all
    incumbent = _fit_with_lpd(base, bic=100.0)
    # too spread for the significance test alone ...
    assert not worse_on_validation(_fit_with_lpd(tail), _fit_with_lpd(base), 2)
    # ... but 25 nats more than the 5 its BIC gain of 10 is worth: vetoed
    assert worse_on_validation(_fit_with_lpd(tail, bic=90.0), incumbent, 2)
    # 8 nats against a gain of 5: inside the margin of EVIDENCE_MARGIN (5) nats, kept
    small = base.copy()
    small[:2] -= 4.0
    assert not worse_on_validation(_fit_with_lpd(small, bic=90.0), incumbent, 2)
    # a BIC gain of 80 (40 nats) outweighs it; a worse BIC is left to the criterion
    assert not worse_on_validation(_fit_with_lpd(tail, bic=20.0), incumbent, 2)
    assert not worse_on_validation(_fit_with_lpd(tail, bic=110.0), incumbent, 2)
    assert not worse_on_validation(_fit_with_lpd(tail, bic=90.0), incumbent, None)


def test_the_validation_champion_is_the_best_mean_validation_density_so_far():
    from wheelgp.search.compositional import validation_champion

    fits = [_fit_with_lpd([0.1, 0.2], 0), _fit_with_lpd([0.5, 0.4], 1), _fit_with_lpd([], 2)]
    assert validation_champion([None, *fits]).row["candidate"] == 1
    assert validation_champion([None, fits[2]]) is None
    # a fit the search may not choose (an unresolved Periodic) is no reference either
    comb = _fit_with_lpd([0.9, 0.9], 3)
    comb.row["status"] = "unresolved"
    assert validation_champion([*fits, comb]).row["candidate"] == 1


def test_validation_veto_needs_a_significant_paired_difference():
    from wheelgp.search.compositional import worse_on_validation

    rng = np.random.default_rng(0)
    base = rng.normal(size=30)
    incumbent = _fit_with_lpd(base)
    # one nat per row worse, consistently: vetoed
    assert worse_on_validation(_fit_with_lpd(base - 1.0 + 0.1 * rng.normal(size=30)), incumbent, 2)
    # better, or worse by less than its noise: kept
    assert not worse_on_validation(_fit_with_lpd(base + 0.5), incumbent, 2)
    noisy = base - 0.05 + rng.normal(size=30)
    assert not worse_on_validation(_fit_with_lpd(noisy), incumbent, 2)
    # switched off, or no per-row densities
    assert not worse_on_validation(_fit_with_lpd(base - 1.0), incumbent, None)
    assert not worse_on_validation(_fit_with_lpd(base - 1.0), _fit_with_lpd([]), 2)


def test_validation_veto_counts_the_rows_of_one_run_as_correlated():
    from wheelgp.search.compositional import worse_on_validation

    rng = np.random.default_rng(3)
    # 6 validation runs of 40 rows; the candidate is worse by a run-level offset that is
    # positive in four runs and negative in two: consistent row by row, not run by run
    runs = np.repeat(np.arange(6), 40)
    offset = np.array([0.6, 0.5, 0.7, 0.4, -0.5, -0.6])[runs]
    base = rng.normal(scale=0.05, size=runs.size)
    incumbent, candidate = _fit_with_lpd(base), _fit_with_lpd(base - offset)
    assert worse_on_validation(candidate, incumbent, 2)
    assert not worse_on_validation(candidate, incumbent, 2, groups=runs)
    # worse in every run: vetoed either way
    steady = _fit_with_lpd(base - 0.5 - 0.1 * rng.random(6)[runs])
    assert worse_on_validation(steady, incumbent, 2, groups=runs)


def test_paired_evidence_by_groups():
    from wheelgp.evaluate.compare import paired_evidence

    rng = np.random.default_rng(4)
    diff = rng.normal(size=50)
    iid = paired_evidence(diff)
    assert iid == pytest.approx((diff.mean(), diff.std(ddof=1) / np.sqrt(50), diff.sum()))
    # singleton groups, or one group, give the independent-rows figures
    assert paired_evidence(diff, np.arange(50)) == pytest.approx(iid)
    assert paired_evidence(diff, np.zeros(50)) == pytest.approx(iid)
    # rows that repeat their run's value: the clustered standard error is the runs' one,
    # and the evidence counts about one row per run (a design effect near 10)
    runs = np.repeat(np.arange(5), 10)
    level = rng.normal(size=5)[runs]
    mean, se, total = paired_evidence(level, runs)
    per_run = level[::10]
    assert mean == pytest.approx(per_run.mean())
    assert se == pytest.approx(per_run.std(ddof=1) / np.sqrt(5))
    assert total == pytest.approx(level.sum() / (se / paired_evidence(level)[1]) ** 2)
    assert abs(total) < abs(level.sum())


#: Periodic and Linear atoms only, fast fits.
CYCLE_SETTINGS = {"n_jobs": 1, "max_iter": 30, "base_kernels": ["Periodic", "DotProduct"]}


def cycle_only_in_training():
    """(X, y, X_val, y_val): noise, plus a cycle on the 50 training rows only."""
    rng = np.random.default_rng(0)
    X = rng.uniform(-2, 2, size=(70, 1))
    y = 0.1 * rng.normal(size=70)
    y[:50] += 0.6 * np.sin(8 * X[:50, 0])
    return X[:50], y[:50], X[50:], y[50:]


def test_compositional_veto_acts_on_the_first_depth_too():
    """A depth-1 kernel the validation rows reject is not chosen even when nothing deeper
    is tried (before, depth 1 was chosen by BIC alone)."""
    args, settings = cycle_only_in_training(), {**CYCLE_SETTINGS, "max_depth": 1}
    plain = search("compositional", *args, {**settings, "val_guard": None})
    guarded = search("compositional", *args, settings)
    was, now = (r.trace[r.trace["chosen"]].iloc[0] for r in (plain, guarded))
    assert "Periodic" in was["expression"] and "Periodic" not in now["expression"]
    assert guarded.info["n_vetoed"] > 0 and plain.info["n_vetoed"] == 0


def test_compositional_expands_the_depth_1_incumbent_even_outside_the_criterions_beam():
    """With a beam of one, BIC's best atom (a cycle the validation rows lack) is vetoed
    as the incumbent; the incumbent (Linear) is the one expanded at depth 2."""
    settings = {**CYCLE_SETTINGS, "max_depth": 2, "beam": 1}
    result = search("compositional", *cycle_only_in_training(), settings)
    trace = result.trace
    depth1 = trace[trace["step"] == 1]
    parents = set(trace.loc[(trace["step"] == 2) & (trace["stage"] == "screen"), "parent"])
    expanded = set(depth1.loc[depth1["candidate"].isin(parents), "expression"])
    assert expanded and all("Periodic" not in e for e in expanded)
    assert "Periodic" in depth1.sort_values("bic").iloc[0]["expression"]


@pytest.mark.slow
def test_compositional_veto_keeps_a_cycle_the_validation_rows_lack_out_of_the_choice():
    """Training rows carry a cycle the validation rows do not: BIC alone adds it, the
    veto (default: two standard errors) keeps the kernel without it."""
    rng = np.random.default_rng(0)
    X = rng.uniform(-2, 2, size=(70, 1))
    y = X[:, 0] + 0.1 * rng.normal(size=70)
    y[:50] += 0.6 * np.sin(8 * X[:50, 0])
    # standard inputs (a rank-Gauss warp would bend the cycle), and the wider start set
    # (two random restarts, fresh data-driven starts) that lets BIC alone find it
    settings = {
        "max_candidates": 30,
        "max_iter": 30,
        "input_transform": "standard",
        "restarts": 2,
        "data_fresh_start": True,
    }
    args = (X[:50], y[:50], X[50:], y[50:])
    plain = search("compositional", *args, {**settings, "val_guard": None})
    guarded = search("compositional", *args, settings)
    was, now = (r.trace[r.trace["chosen"]].iloc[0] for r in (plain, guarded))
    assert "Periodic" in was["expression"] and "Periodic" not in now["expression"]
    assert now["val_nlpd"] < was["val_nlpd"] and now["bic"] > was["bic"]
    assert guarded.info["n_vetoed"] > 0
    with pytest.raises(ValueError, match="val_guard"):
        search("compositional", *args, {**settings, "val_guard": -1})


def test_a_periodic_finer_than_the_input_spacing_is_unresolved():
    from wheelgp.search.compositional import unresolved_periodic

    spacings = [0.03, 0.5]
    # the comb of the recovery benchmark's SE(d0) x Linear(d1) draw 8: period 0.131,
    # length scale 0.078, on an input whose median spacing is 0.03
    comb = Base("Periodic", 0, {"length_scale": 0.078, "periodicity": 0.131})
    assert "Periodic(d0)" in unresolved_periodic(comb * Base("RBF", 1), spacings)
    # a smooth cycle on the same input: local length scale 0.8 * 1 / 2pi = 0.13
    smooth = Base("Periodic", 0, {"length_scale": 1.0, "periodicity": 0.8})
    assert unresolved_periodic(smooth + Base("RBF", 1, {"length_scale": 0.01}), spacings) is None
    # the limit is spacing / pi: the same comb on the coarser input 1 is unresolved too,
    # a cycle just above that input's limit (0.5 / pi = 0.159) is not
    assert unresolved_periodic(
        Base("Periodic", 1, {"length_scale": 1.0, "periodicity": 0.8}), spacings
    )
    above = Base("Periodic", 1, {"length_scale": 1.0, "periodicity": 1.01})
    assert unresolved_periodic(above, spacings) is None
    # unfitted kernels have no values to judge
    assert unresolved_periodic(Base("Periodic", 0), spacings) is None


def test_a_periodic_start_at_twice_the_periodogram_period_finds_the_fundamental():
    """A cycle whose second harmonic is stronger than its fundamental: the periodogram
    peaks at half the period, and the Periodic atom still ends at the true period."""
    from wheelgp.search.starts import data_driven_theta, residual_period, subharmonic_theta

    rng = np.random.default_rng(0)
    x, period = np.linspace(0.0, 10.0, 120), 1.3
    y = 0.6 * np.sin(2 * np.pi * x / period) + np.sin(4 * np.pi * x / period + 0.7)
    y += 0.1 * rng.normal(size=len(x))
    rows = rng.permutation(len(x))
    train, val = np.sort(rows[:90]), np.sort(rows[90:])
    assert residual_period(x[train], y[train]) == pytest.approx(period / 2, rel=0.05)
    X = x[:, None]
    atom = parse_kernel("Constant * Periodic(d0) + White")
    theta = data_driven_theta(atom, X[train], y[train] - y[train].mean(), y[train])
    doubled = subharmonic_theta(atom, X[train], y[train] - y[train].mean(), y[train])
    assert np.allclose(doubled - theta, [0.0, 0.0, np.log(2.0), 0.0])
    assert subharmonic_theta(parse_kernel("Constant * RBF(d0) + White"), X, y, y) is None
    only_periodic = {"max_depth": 1, "base_kernels": ["Periodic"], "ard_bases": []}
    settings = {**only_periodic, "all_input_bases": [], "input_transform": "standard"}
    result = search("compositional", X[train], y[train], X[val], y[val], settings, 0)
    (fitted,) = [b for b in result.kernel.bases() if b.name == "Periodic"]
    found = fitted.params["periodicity"] * result.info["x_scale"][0]
    assert found == pytest.approx(period, rel=0.02)


def test_blas_threads_sets_the_thread_limit_of_every_candidate_fit(monkeypatch):
    limits = []
    real = candidates.threadpool_limits

    def recording(limits_=None, **kwargs):
        limits.append(kwargs.get("limits", limits_))
        return real(**kwargs) if limits_ is None else real(limits_, **kwargs)

    monkeypatch.setattr(candidates, "threadpool_limits", recording)
    X, y, Xv, yv = linear_data()
    settings = {**FAST, "blas_threads": 3, "base_kernels": ["RBF", "DotProduct"]}
    search("forward_bic", X, y, Xv, yv, settings)
    assert limits and set(limits) == {3}
