"""Multi-fidelity surrogates: AR1, NARGP, pairing checks, nested subsets, intervals, cost."""

import copy
import json

import numpy as np
import pandas as pd
import pytest
from conftest import REPO

from wheelgp.config import ConfigError, load_config, validate_config
from wheelgp.gp.fit import fit_gp
from wheelgp.gp.runs import RowRuns
from wheelgp.kernels import KernelExpr, OnColumns, parse_kernel
from wheelgp.multifidelity.cost import SimulationClock, point_costs, seconds_per_run
from wheelgp.multifidelity.intervals import curve_table
from wheelgp.multifidelity.models import AR1, NARGP, LowFidelityGP, on_input_columns
from wheelgp.multifidelity.pairing import (
    PairingError,
    check_pair_config,
    check_paired_runs,
    low_fidelity_runs,
    nested_run_subsets,
    resolve_sizes,
)
from wheelgp.multifidelity.study import (
    Fidelity,
    choose_kernel_method,
    multifidelity_curve,
    per_run_scores,
)

KERNEL = parse_kernel("Constant * RBF(ard) + White")


def f_low(X):
    return np.sin(3.0 * X[:, 0]) + X[:, 1]


def low_gp(rng, n=150, noise=0.05):
    X = rng.uniform(-1, 1, (n, 2))
    return LowFidelityGP.fit(KERNEL, X, f_low(X) + noise * rng.normal(size=n))


# ----------------------------------------------------------------------------- models
def test_on_columns_kernel_sees_only_its_columns():
    X = np.random.default_rng(0).normal(size=(6, 3))
    inner = on_input_columns(parse_kernel("RBF(ard)"), [0, 1]).kernel
    moved = X.copy()
    moved[:, 2] += 10.0  # the column the kernel must ignore
    k = OnColumns(inner, (0, 1))
    np.testing.assert_allclose(k(X), k(moved))
    np.testing.assert_allclose(k(X), inner(X[:, :2]))


def test_ar1_recovers_rho_within_its_interval():
    rng = np.random.default_rng(0)
    low = low_gp(rng)
    X = rng.uniform(-1, 1, (40, 2))
    y = 1.5 * f_low(X) + 0.5 * np.cos(2 * X[:, 1]) + 0.1 * rng.normal(size=40)
    rho, std = AR1(KERNEL).fit(X, y, low.predict(X)[0]).rho_posterior()
    assert abs(rho[0] - 1.5) <= 1.96 * std[0]
    assert std[0] < 0.05  # an informative interval, not a vacuous one


def _drifting_runs(rng, runs=12, steps=20, rho=1.5):
    """High-fidelity runs whose residual drifts within each run (an OU process of
    variance 0.25, 15 steps): trajectories through the inputs, as the simulated runs."""
    run = np.repeat(np.arange(runs), steps)
    step = np.tile(np.arange(steps), runs).astype(float)
    X = np.empty((len(run), 2))
    drift = np.empty(len(run))
    a = np.exp(-1 / 15)
    for r in range(runs):
        start, direction = rng.uniform(-1, 1, 2), rng.normal(size=2)
        X[run == r] = np.clip(start + 0.05 * np.outer(np.arange(steps), direction), -1, 1)
        d = np.empty(steps)
        d[0] = rng.normal()
        for t in range(1, steps):
            d[t] = a * d[t - 1] + np.sqrt(1 - a * a) * rng.normal()
        drift[run == r] = 0.5 * d
    y = rho * f_low(X) + drift + 0.02 * rng.normal(size=len(run))
    return X, y, RowRuns(run.astype(str), step)


@pytest.mark.slow
def test_run_aware_delta_recovers_rho_where_white_noise_threads_the_runs():
    """White-noise δ follows each run's drift with short length scales and moves ρ; with
    the run term δ takes the drift (its time scale near the true 15 steps) and ρ's
    interval covers the truth in every draw, closer on average than white noise's."""
    from dataclasses import replace

    from wheelgp.gp.fit import PROTOCOL

    run_config = replace(PROTOCOL, noise="run")
    errors = {"run": [], "white": []}
    for seed in range(2, 6):
        rng = np.random.default_rng(seed)
        low = low_gp(rng)
        X, y, runs = _drifting_runs(rng)
        m = low.predict(X)[0]
        ar1 = AR1(KERNEL, config=run_config).fit(X, y, m, runs)
        rho, std = ar1.rho_posterior()
        assert abs(rho[0] - 1.5) <= 1.96 * std[0], (seed, rho[0], std[0])
        assert 5.0 < ar1.model_.run_term_.time_scale < 40.0
        errors["run"].append(abs(rho[0] - 1.5))
        errors["white"].append(abs(AR1(KERNEL).fit(X, y, m).rho_posterior()[0][0] - 1.5))
    assert np.mean(errors["run"]) < 0.6 * np.mean(errors["white"])
    with pytest.raises(ValueError, match="run_id and step"):
        AR1(KERNEL, config=run_config).fit(X, y, m)


def test_a_linear_rho_follows_a_gain_that_drifts_across_the_inputs():
    rng = np.random.default_rng(1)
    low = low_gp(rng)
    X = rng.uniform(-1, 1, (60, 2))
    gain = 1.0 + 0.8 * X[:, 0]  # the low fidelity's scale changes along input 0
    y = gain * f_low(X) + 0.05 * rng.normal(size=60)
    m = low.predict(X)[0]
    linear = AR1(KERNEL, "linear").fit(X, y, m)
    rho, std = linear.rho_posterior(X)
    assert np.corrcoef(rho, gain)[0, 1] > 0.9
    assert np.mean(np.abs(rho - gain) <= 2.5 * std + 0.1) > 0.8
    constant, _ = AR1(KERNEL).fit(X, y, m).rho_posterior()
    assert constant.shape == (1,) and rho.shape == (60,)


@pytest.mark.slow
def test_ar1_rho_is_not_shrunk_when_a_flexible_delta_could_absorb_it():
    # a large smooth discrepancy and a search kernel fitted to y itself: rho * f_low is
    # weakly identified. A Gaussian prior on rho whose scale is fitted by marginal
    # likelihood shrinks rho towards 0 with an interval that excludes the truth (here
    # 0.13 +- 0.32 and 0.47 +- 0.49 in two of five draws, mean 0.69); the flat prior's
    # GLS estimate keeps the truth inside its interval in every draw
    estimates = []
    for seed in range(5):
        rng = np.random.default_rng(seed)
        low = low_gp(rng)
        X = rng.uniform(-1, 1, (40, 2))
        delta = 3.0 * np.sin(2.5 * X[:, 1] + 2.0 * X[:, 0])
        y = 1.5 * f_low(X) + delta + 0.3 * rng.normal(size=40)
        start = KernelExpr.from_sklearn(fit_gp(KERNEL, X, y).kernel_)
        rho, std = AR1(start).fit(X, y, low.predict(X)[0]).rho_posterior()
        assert abs(rho[0] - 1.5) <= 1.96 * std[0], (seed, rho[0], std[0])
        estimates.append(rho[0])
    assert np.mean(estimates) > 1.0


def test_ar1_recovers_a_negative_rho():
    rng = np.random.default_rng(1)
    low = low_gp(rng)
    X = rng.uniform(-1, 1, (40, 2))
    y = -0.8 * f_low(X) + 0.3 * X[:, 0] + 0.1 * rng.normal(size=40)
    rho, std = AR1(KERNEL).fit(X, y, low.predict(X)[0]).rho_posterior()
    assert abs(rho[0] + 0.8) <= 1.96 * std[0]


def test_ar1_variance_carries_the_low_fidelity_uncertainty():
    rng = np.random.default_rng(2)
    low = low_gp(rng)
    X = rng.uniform(-1, 1, (40, 2))
    model = AR1(KERNEL).fit(X, 2.0 * f_low(X) + 0.05 * rng.normal(size=40), low.predict(X)[0])
    Xt = rng.uniform(-1, 1, (20, 2))
    mean, var = low.predict(Xt)
    _, std_certain = model.predict(Xt, mean, np.zeros_like(var))
    _, std = model.predict(Xt, mean, var + 1.0)
    rho, _ = model.rho_posterior()
    # adding 1 to the low-fidelity variance adds about rho^2 to the predictive variance
    np.testing.assert_allclose(std**2 - std_certain**2, rho[0] ** 2 + var, rtol=0.05)


def test_nargp_beats_ar1_on_a_nonlinear_pair():
    rng = np.random.default_rng(0)
    low = low_gp(rng, n=200, noise=0.01)
    X = rng.uniform(-1, 1, (40, 2))
    y = f_low(X) ** 2 + 0.01 * rng.normal(size=40)
    Xt = rng.uniform(-1, 1, (300, 2))
    yt = f_low(Xt) ** 2
    mt, vt = low.predict(Xt)
    m = low.predict(X)[0]
    errors = {}
    for name, model in (("ar1", AR1(KERNEL)), ("nargp", NARGP(KERNEL, n_samples=16))):
        mean, _ = model.fit(X, y, m).predict(Xt, mt, vt)
        errors[name] = np.sqrt(np.mean((yt - mean) ** 2))
    assert errors["nargp"] < 0.7 * errors["ar1"]


@pytest.mark.slow
def test_nargp_linear_mean_estimates_the_linear_part_and_extrapolates_with_it():
    rng = np.random.default_rng(4)
    low = low_gp(rng, n=200, noise=0.01)
    X = rng.uniform(-1, 1, (40, 2))
    y = 2.0 * f_low(X) + 0.1 * np.sin(3 * X[:, 1]) + 0.01 * rng.normal(size=40)
    model = NARGP(KERNEL, n_samples=4, linear_mean=True).fit(X, y, low.predict(X)[0])
    gp = model.model_.pipeline[-1]
    scale = gp._y_train_std / model.model_.pipeline[0].scale_[-1]  # per unit of m
    assert gp.beta_[0] * scale == pytest.approx(2.0, abs=0.2)
    Xt = rng.uniform(-1, 1, (50, 2))
    mt, vt = low.predict(Xt)
    mean, std = model.predict(Xt, mt, vt)
    assert np.sqrt(np.mean((mean - 2.0 * f_low(Xt)) ** 2)) < 0.2 and np.all(std > 0)


@pytest.mark.slow
def test_nargp_prediction_is_seeded():
    rng = np.random.default_rng(3)
    low = low_gp(rng)
    X = rng.uniform(-1, 1, (30, 2))
    m = low.predict(X)[0]
    y = f_low(X) ** 2
    Xt = rng.uniform(-1, 1, (10, 2))
    mt, vt = low.predict(Xt)
    a = NARGP(KERNEL, 8, random_state=5).fit(X, y, m).predict(Xt, mt, vt)
    b = NARGP(KERNEL, 8, random_state=5).fit(X, y, m).predict(Xt, mt, vt)
    np.testing.assert_array_equal(a[1], b[1])


# ----------------------------------------------------------------------------- pairing
SIMULATED = {
    "terra": {"simulate": {"fidelity": "terra", "runs": 20, "seed": 1}},
    "scm": {"simulate": {"fidelity": "scm", "runs": 8, "seed": 1}},
}


def test_pair_with_different_scenario_seeds_is_refused_naming_both():
    datasets = copy.deepcopy(SIMULATED)
    datasets["scm"]["simulate"]["seed"] = 2
    with pytest.raises(PairingError, match=r"low: terra, high: scm.*terra.simulate.seed = 1.*scm"):
        check_pair_config("terra", "scm", datasets)


def test_pair_with_more_high_than_low_runs_is_refused():
    datasets = copy.deepcopy(SIMULATED)
    datasets["scm"]["simulate"]["runs"] = 30
    with pytest.raises(PairingError, match=r"scm has 30 runs but terra only 20"):
        check_pair_config("terra", "scm", datasets)


def test_matching_simulated_pair_is_accepted():
    check_pair_config("terra", "scm", SIMULATED)


def test_unpaired_run_ids_are_refused_naming_both_datasets():
    with pytest.raises(PairingError, match=r"2 run id\(s\) of mine have no run in terra: b, c"):
        check_paired_runs("terra", "mine", ["a", "x"], ["a", "b", "c"])


def test_mismatched_pair_is_a_config_error_at_parse_time():
    data = {"datasets": copy.deepcopy(SIMULATED)}
    data["datasets"]["scm"]["simulate"]["seed"] = 7
    data["multifidelity"] = {"pairs": [{"low": "terra", "high": "scm"}]}
    with pytest.raises(ConfigError, match=r"multifidelity.pairs.0: .*not paired"):
        validate_config(data)


def test_unsimulated_dataset_in_a_pair_needs_a_cost_per_run():
    data = {"datasets": copy.deepcopy(SIMULATED)}
    data["datasets"]["mine"] = {"runs": {"folder": "data/raw/mine"}}
    data["multifidelity"] = {"pairs": [{"low": "terra", "high": "mine"}]}
    with pytest.raises(ConfigError, match=r"multifidelity.cost_per_run.mine is required"):
        validate_config(data)
    data["multifidelity"]["cost_per_run"] = {"mine": 30.0}
    validate_config(data)


def test_multifidelity_overlay_config_is_valid():
    loaded = load_config(REPO / "config" / "multifidelity.yaml")
    assert loaded["multifidelity"]["high_runs"] == [5, 10, 20, 40, "all"]
    assert loaded["multifidelity"]["pairs"] == [{"low": "terra", "high": "scm"}]
    assert loaded["study"] == "multifidelity" and set(loaded["datasets"]) == {"terra", "scm"}
    assert load_config(REPO / "config" / "config.yaml")["multifidelity"]["pairs"]


def test_low_fidelity_training_runs_exclude_high_test_scenarios():
    assert low_fidelity_runs(["r1", "r2", "r3", "r4"], ["r2", "r9"]) == ["r1", "r3", "r4"]


def test_subsets_of_one_seed_are_nested_and_seeds_differ():
    runs = [f"run_{i:02d}" for i in range(30)]
    a = nested_run_subsets(runs, [5, 10, 30], seed=0)
    assert set(a[5]) < set(a[10]) < set(a[30]) == set(runs)
    assert nested_run_subsets(runs, [5], seed=1)[5] != a[5]
    assert nested_run_subsets(runs, [5], seed=0)[5] == a[5]


def test_sizes_cap_at_the_available_runs_and_all_means_every_run():
    assert resolve_sizes([5, 10, 100, "all"], 12) == [5, 10, 12]


# ----------------------------------------------------------------------------- curve
def per_run_table(sse_by_model, rows=10):
    records = []
    for model, sse in sse_by_model.items():
        for seed, values in enumerate(sse):
            for run, value in enumerate(values):
                records.append(
                    dict(
                        model=model,
                        n_high_runs=5,
                        seed=seed,
                        run_id=f"r{run}",
                        status="ok",
                        n_rows=rows,
                        sse=value,
                        nlpd_sum=float(rows),
                        inside95=float(rows),
                    )
                )
    return pd.DataFrame(records)


def test_reference_against_itself_has_a_zero_interval():
    table = curve_table(per_run_table({"single_gp": [[1.0, 4.0, 9.0, 2.0]]}), "single_gp", 200)
    row = table.iloc[0]
    assert row["rmse_diff_low"] == row["rmse_diff_high"] == 0.0
    assert row["rmse_ratio"] == 1.0
    assert not row["beats_reference"]


def test_one_test_run_gives_no_interval_and_no_claim():
    per_run = per_run_table({"single_gp": [[4.0]], "ar1": [[1.0]]})
    ar1 = curve_table(per_run, "single_gp", 100).set_index("model").loc["ar1"]
    assert ar1["rmse_ratio"] == pytest.approx(0.5)
    assert np.isnan(ar1["rmse_diff_high"]) and not ar1["beats_reference"]


def test_rmse_is_mean_over_seeds_of_per_seed_rmse():
    per_run = per_run_table({"single_gp": [[10.0, 10.0], [40.0, 40.0]]})
    rmse = curve_table(per_run, "single_gp", 100)["rmse"].iloc[0]
    assert rmse == pytest.approx((1.0 + 2.0) / 2)  # sqrt(20/20) and sqrt(80/20)


def test_a_failed_fit_scores_nan_not_a_perfect_zero_error():
    nan = np.full(3, np.nan)
    frame = per_run_scores(np.array(["r1", "r0", "r1"]), np.ones(3), nan, nan)
    assert frame["run_id"].tolist() == ["r0", "r1"] and frame["n_rows"].tolist() == [1, 2]
    assert frame[["sse", "nlpd_sum", "inside95"]].isna().all().all()


def test_identical_rows_in_every_run_give_the_rows_own_score_in_every_resample():
    # every run has the same sse per row: whichever runs are drawn, RMSE is the same
    table = curve_table(per_run_table({"single_gp": [[4.0, 4.0, 4.0, 4.0]]}), "single_gp", 200)
    row = table.iloc[0]
    assert row["rmse_low"] == pytest.approx(row["rmse"]) == pytest.approx(row["rmse_high"])


def test_uniformly_better_model_beats_the_reference():
    sse = np.array([[9.0, 16.0, 4.0, 25.0, 9.0, 1.0]])
    table = curve_table(per_run_table({"single_gp": sse, "ar1": sse / 4}), "single_gp", 500)
    ar1 = table[table["model"] == "ar1"].iloc[0]
    assert ar1["rmse_ratio"] == pytest.approx(0.5)
    assert ar1["rmse_diff_high"] < 0 and ar1["beats_reference"]


@pytest.mark.slow
@pytest.mark.parametrize("noise", ["white", "run"])
def test_curve_on_a_tiny_synthetic_pair_scores_every_model_on_every_test_run(noise):
    rng = np.random.default_rng(0)

    def table(runs, fidelity_scale):
        frames = []
        for run in runs:
            X = rng.uniform(-1, 1, (12, 2))
            y = fidelity_scale * f_low(X) + (0.3 * X[:, 0] if fidelity_scale != 1 else 0)
            frame = {"run_id": run, "step": np.arange(12), "a": X[:, 0], "b": X[:, 1], "y": y}
            frames.append(pd.DataFrame(frame))
        return pd.concat(frames, ignore_index=True)

    runs = [f"run_{i:02d}" for i in range(12)]
    low = Fidelity("lo", table(runs[:10], 1.0), ["a", "b"], "y", KERNEL, runs)
    high = Fidelity(
        "hi",
        table(runs[:6], 2.0),
        ["a", "b"],
        "y",
        KERNEL,
        runs[:9],
        validation=table(runs[6:8], 2.0),
        test=table(runs[8:9], 2.0),
    )
    settings = {
        "high_runs": [2, "all"],
        "seeds": 1,
        "train_subsample": 40,
        "nargp_samples": 2,
        "noise": noise,
    }
    evaluation = {"peers": {"hgb_max_iter": 10, "hgb_grid": {"max_leaf_nodes": [7, 15]}}}
    per_run, rho, timings, fitted = multifidelity_curve(low, high, settings, evaluation=evaluation)
    assert sorted(per_run["n_high_runs"].unique()) == [2, 6]
    assert per_run.groupby("model").size().to_dict() == dict.fromkeys(
        ["ar1", "hgb", "hgb_with_low", "nargp", "single_gp"], 2
    )
    assert fitted["n_low_runs"] == 9  # run_08 is a high-fidelity test scenario
    assert set(per_run.loc[per_run["model"] == "hgb", "n_low_runs"]) == {0}
    assert len(rho) == 2 and np.all(np.abs(rho["rho"] - 2.0) < 0.5)
    assert ("run_term" in fitted["low_gp"]) == (noise == "run")
    assert fitted["low_gp"]["config"]["noise"] == noise


def test_kernel_of_the_method_with_the_lowest_validation_rmse_is_chosen():
    assert choose_kernel_method({"b": 2.0, "a": 2.0, "c": None, "d": 3.0}) == "a"


# ----------------------------------------------------------------------------- cost
def test_cost_of_a_point_counts_low_runs_only_for_models_that_use_them():
    per_run = pd.DataFrame(
        {"model": ["single_gp", "ar1"], "n_high_runs": [5, 5], "n_low_runs": [0, 100]}
    )
    cost = point_costs(per_run, low_seconds=0.1, high_seconds=2.0).set_index("model")
    assert cost.loc["single_gp", "simulation_seconds"] == pytest.approx(10.0)
    assert cost.loc["ar1", "simulation_seconds"] == pytest.approx(20.0)


def test_configured_cost_wins_over_the_measured_one_and_a_missing_one_is_named():
    measured = SimulationClock().cost("scm", 4, 1)
    assert json.loads(json.dumps(measured))["runs"] == 4
    assert seconds_per_run("scm", measured, {"scm": 3.0}) == 3.0
    assert seconds_per_run("scm", {"seconds_per_run": 0.5}, {}) == 0.5
    with pytest.raises(ValueError, match=r"multifidelity.cost_per_run.mine"):
        seconds_per_run("mine", None, {})
