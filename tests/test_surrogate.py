"""The deployable surrogate: export, format, reproduction of the pipeline, online steps, CLI."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from threadpoolctl import threadpool_limits

from wheelgp.contract import KINEMATIC_COLUMNS, RUN_ID, STEP
from wheelgp.evaluate import evaluate_method
from wheelgp.evaluate.models import basic_kernel
from wheelgp.features.derived import derive_inputs, resolve_derived_settings
from wheelgp.kernels import KernelExpr
from wheelgp.pca import fit_pca
from wheelgp.surrogate import FORMAT, Surrogate, SurrogateError
from wheelgp.surrogate.build import build_surrogate, choose_posterior, reproduction
from wheelgp.surrogate.posterior import Posterior, export_posterior, noise_variance

TARGET = "force_x"
LEAKS = ["force_y", "force_z", "torque_x", "torque_y", "torque_z"]
DERIVED = ["velocity_x", "angular_velocity_y", "slip", "slip_relaxed_50mm_u1", "slip_mean30"]
THESIS = ["velocity_x", "angular_velocity_y", "gravity_x"]
SETTINGS = {
    "train_subsample": 80,
    "tuning": {"n_restarts": [0], "input_scaling": ["standard"], "noise_floor": [None]},
}
EXACT = {**SETTINGS, "sparse": {"exact_row_limit": None}}
SPARSE = {**SETTINGS, "sparse": {"exact_row_limit": 100, "inducing": 24}}


def raw_runs(n_runs: int = 12, rows: int = 40, seed: int = 0) -> pd.DataFrame:
    """Runs in the ingest contract: a wheel speeding up or braking, force from its slip."""
    rng = np.random.default_rng(seed)
    frames = []
    t = np.arange(rows) / 300
    for i in range(n_runs):
        frame = pd.DataFrame(
            0.01 * rng.normal(size=(rows, len(KINEMATIC_COLUMNS))), columns=KINEMATIC_COLUMNS
        )
        v = 0.05 + 0.03 * rng.random() + 0.02 * np.sin(40 * t + i)
        omega = (v / 0.125) * (1 + 0.3 * rng.normal() + 0.2 * np.cos(30 * t))
        frame["velocity_x"] = v
        frame["angular_velocity_y"] = omega
        frame["gravity_x"] = 0.5 * rng.normal() + 0.0 * t
        slip = (omega * 0.125 - v) / np.maximum(np.abs(omega * 0.125), np.abs(v))
        frame[TARGET] = 30 * np.tanh(3 * slip) + 5 * frame["gravity_x"] + rng.normal(size=rows)
        frame.insert(0, STEP, np.arange(rows, dtype=np.int32))
        frame.insert(0, RUN_ID, f"run_{i:02d}")
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


DERIVE = resolve_derived_settings({"relaxation_length": [0.05, 0.02], "shear_unloading": [1]})


def study(features, settings, use_pca=False):
    """One dataset through derive, split by run, (PCA), evaluation: the pipeline's steps."""
    raw = raw_runs()
    derived, _ = derive_inputs(raw, None, DERIVE, [TARGET, *LEAKS])
    runs = sorted(derived[RUN_ID].unique())
    parts = {
        "train": derived[derived[RUN_ID].isin(runs[:8])],
        "validation": derived[derived[RUN_ID].isin(runs[8:10])],
        "test": derived[derived[RUN_ID].isin(runs[10:])],
    }
    pca = None
    model_parts, inputs = parts, list(features)
    if use_pca:
        pca = fit_pca(parts["train"], list(features), 0.95)
        inputs = pca.component_names[: pca.n_components]
        model_parts = {}
        for name, frame in parts.items():
            scores = pca.transform(frame)
            scores[[RUN_ID, STEP, TARGET]] = frame[[RUN_ID, STEP, TARGET]].to_numpy()
            scores[TARGET] = scores[TARGET].astype(float)
            model_parts[name] = scores
    kernel = KernelExpr.from_sklearn(basic_kernel(len(inputs), ard=True)).to_json()
    with threadpool_limits(1):
        *_, predictions, models = evaluate_method(
            kernel,
            model_parts["train"],
            model_parts["validation"],
            model_parts["test"],
            inputs,
            TARGET,
            settings,
            return_predictions=True,
            return_models=True,
        )
    return parts, model_parts, inputs, pca, predictions, models


def deploy(parts, inputs, features, pca, model, tmp_path, name="method"):
    meta, arrays = export_posterior(model)
    meta["status"] = "ok"
    val = parts[1]["validation"]
    chosen, selection = choose_posterior(
        {name: (meta, arrays)}, val[inputs].to_numpy(float), val[TARGET].to_numpy(float)
    )
    surrogate = build_surrogate(
        name=chosen,
        posterior=(meta, arrays),
        train=parts[0]["train"],
        features=features,
        target=TARGET,
        derive_settings=DERIVE,
        excluded=[TARGET, *LEAKS],
        pca=pca.to_json() if pca else None,
        model_inputs=inputs,
        selection=selection,
        provenance={"dataset": "synthetic", "config_hash": "test"},
    )
    surrogate.save(tmp_path / "surrogate")
    return Surrogate.load(tmp_path / "surrogate")


CASES = {
    "exact-derived": (DERIVED, EXACT, False, "exact"),
    "sparse-derived": (DERIVED, SPARSE, False, "sparse"),
    "exact-thesis": (THESIS, EXACT, False, "exact"),
    "sparse-thesis-pca": (THESIS, SPARSE, True, "sparse"),
    "exact-derived-pca": (DERIVED, EXACT, True, "exact"),
}


@pytest.fixture(scope="module", params=list(CASES))
def deployed(request, tmp_path_factory):
    features, settings, use_pca, kind = CASES[request.param]
    parts, model_parts, inputs, pca, predictions, models = study(features, settings, use_pca)
    assert models["final"].kind == kind
    surrogate = deploy(
        (parts, model_parts), inputs, features, pca, models["final"], tmp_path_factory.mktemp("s")
    )
    return surrogate, parts, predictions["final"]


def test_loaded_surrogate_reproduces_the_pipeline_test_predictions_from_raw_rows(deployed):
    surrogate, parts, (mean, std) = deployed
    test = parts["test"]
    raw = test[[RUN_ID, STEP, *KINEMATIC_COLUMNS]].drop(columns=[TARGET, *LEAKS])
    out = surrogate.predict(raw.sample(frac=1.0, random_state=0))  # any row order
    out = out.sort_values([RUN_ID, STEP]).reset_index(drop=True)
    np.testing.assert_allclose(out["mean"], mean, rtol=1e-8, atol=1e-8 * np.abs(mean).max())
    np.testing.assert_allclose(out["std"], std, rtol=1e-8)
    ref = pd.DataFrame({RUN_ID: test[RUN_ID].to_numpy(), STEP: test[STEP].to_numpy()})
    ref["mean"], ref["std"] = mean, std
    rep = reproduction(surrogate, test, ref)
    assert rep["max_relative_mean"] < 1e-8 and rep["max_relative_std"] < 1e-8


def test_online_steps_equal_predict_on_the_whole_run(deployed):
    surrogate, parts, _ = deployed
    run = parts["test"][parts["test"][RUN_ID] == parts["test"][RUN_ID].iloc[0]]
    batch = surrogate.predict(run)
    stepper = surrogate.online()
    for state_of in (lambda r: r, lambda r: r[surrogate.raw_columns].to_numpy()):
        stepper.reset()
        online = np.array([stepper.step(state_of(row)) for _, row in run.iterrows()])
        np.testing.assert_allclose(online[:, 0], batch["mean"], rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(online[:, 1], batch["std"], rtol=1e-10)


def test_far_out_of_domain_rows_are_flagged(deployed):
    surrogate, parts, _ = deployed
    test = parts["test"].copy()
    assert surrogate.predict(parts["train"])["in_domain"].all()
    test.loc[test.index[:5], "velocity_x"] = 10 * parts["train"]["velocity_x"].max()
    flags = surrogate.predict(test)["in_domain"].to_numpy()
    assert not flags[:5].any()


def test_noise_section_adds_the_new_run_variance():
    noise = {"version": 1, "white_variance": 0.5, "new_run_variance": 0.25}
    assert noise_variance(noise) == 0.75
    assert noise_variance(noise, new_run=False) == 0.5
    with pytest.raises(ValueError, match="noise section version"):
        noise_variance({**noise, "version": 2})


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    parts, model_parts, inputs, pca, _, models = study(DERIVED, SPARSE)
    surrogate = deploy(
        (parts, model_parts), inputs, DERIVED, pca, models["final"], tmp_path_factory.mktemp("f")
    )
    return surrogate.path, parts


def test_format_version_mismatch_is_a_clear_error(folder, tmp_path):
    path, _ = folder
    meta = json.loads((path / "surrogate.json").read_text())
    assert meta["format"] == FORMAT
    bad = tmp_path / "old"
    bad.mkdir()
    (bad / "arrays.npz").write_bytes((path / "arrays.npz").read_bytes())
    (bad / "surrogate.json").write_text(json.dumps({**meta, "format": "wheelgp.surrogate/0"}))
    with pytest.raises(SurrogateError, match="format 'wheelgp.surrogate/0', this library reads"):
        Surrogate.load(bad)
    with pytest.raises(SurrogateError, match="no such file"):
        Surrogate.load(tmp_path / "nowhere")


def test_bad_rows_name_the_column(folder):
    path, parts = folder
    surrogate = Surrogate.load(path)
    rows = parts["test"].copy()
    with pytest.raises(SurrogateError, match="column velocity_x: missing"):
        surrogate.predict(rows.drop(columns="velocity_x"))
    rows.loc[rows.index[3], "gravity_x"] = np.nan
    with pytest.raises(SurrogateError, match="row 4 column gravity_x"):
        surrogate.predict(rows)


def cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "wheelgp", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
    )


def test_cli_predicts_files_and_folders_and_counts_rows_outside_the_domain(folder, tmp_path):
    path, parts = folder
    runs = tmp_path / "new_runs"
    runs.mkdir()
    test = parts["test"]
    ids = sorted(test[RUN_ID].unique())
    for i, run_id in enumerate(ids):
        run = test[test[RUN_ID] == run_id][list(KINEMATIC_COLUMNS)].copy()
        if i == 0:
            run.iloc[:7, run.columns.get_loc("velocity_x")] *= 10 * (
                parts["train"]["velocity_x"].max() / run["velocity_x"].max()
            )
            run.to_csv(runs / f"{run_id}.csv", index=False)
        else:
            run.drop(columns=[TARGET]).to_parquet(runs / f"{run_id}.parquet", index=False)
    out = tmp_path / "predictions.parquet"
    result = cli("predict", path, runs, "-o", out, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    predicted = pd.read_parquet(out)
    assert len(predicted) == len(test)
    assert (~predicted["in_domain"]).sum() >= 7
    outside = int((~predicted["in_domain"]).sum())
    assert f" {outside} row(s)" in result.stdout and "outside the training domain" in result.stdout
    # bad input: one line naming file, row and column; nothing written
    bad = tmp_path / "bad"
    bad.mkdir()
    run = test[test[RUN_ID] == ids[0]][list(KINEMATIC_COLUMNS)].astype(object)
    run.iloc[4, run.columns.get_loc("velocity_x")] = "abc"
    run.to_csv(bad / "run_bad.csv", index=False)
    target = tmp_path / "never.parquet"
    result = cli("predict", path, bad, "-o", target, cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0 and "Traceback" not in result.stderr
    assert "run_bad.csv row 5 (line 6) column velocity_x" in result.stderr
    assert not target.exists()


def test_choice_is_the_lowest_validation_score_or_the_named_model():
    """``surrogate.model: auto`` takes the lowest validation criterion; a name (a study that
    wants a particular method deployed, e.g. the simplest kernel) overrides it; a failed fit
    is never deployed."""
    from wheelgp.gp.fit import fit_gp

    rng = np.random.default_rng(0)
    X = rng.normal(size=(80, 2))
    y = np.sin(2 * X[:, 0]) + 0.05 * rng.normal(size=80)
    good = export_posterior(fit_gp(basic_kernel(2, ard=True), X, y))
    poor = export_posterior(fit_gp(basic_kernel(2, ard=True), X[:, ::-1] * 0, y))
    for meta, _ in (good, poor):
        meta["status"] = "ok"
    failed = ({"format": good[0]["format"], "status": "failed: LinAlgError"}, {})
    candidates = {"poor": poor, "good": good, "broken": failed}
    Xv = rng.normal(size=(40, 2))
    yv = np.sin(2 * Xv[:, 0])
    chosen, table = choose_posterior(candidates, Xv, yv, "validation_rmse")
    assert chosen == "good" and table.set_index("candidate").loc["good", "chosen"]
    assert choose_posterior(candidates, Xv, yv, "validation_rmse", "poor")[0] == "poor"
    with pytest.raises(SurrogateError, match="surrogate.model: 'nope'"):
        choose_posterior(candidates, Xv, yv, "validation_rmse", "nope")
    with pytest.raises(SurrogateError, match="broken model's fit failed"):
        choose_posterior(candidates, Xv, yv, "validation_rmse", "broken")


@pytest.mark.parametrize("kind", ["exact", "sparse"])
def test_a_run_aware_fit_exports_its_new_run_variance(kind):
    """With the run term (evaluate.settings.noise: run) the posterior's weights include it
    and a new run's row adds its prior variance: the exported posterior predicts what the
    fitted model predicts."""
    from wheelgp.gp.fit import FitConfig, fit_gp, fit_sparse, predict_gp
    from wheelgp.gp.runs import RowRuns

    rng = np.random.default_rng(1)
    runs = RowRuns(np.repeat(np.arange(6), 20).astype(str), np.tile(np.arange(20.0), 6))
    X = rng.normal(size=(120, 2))
    drift = np.repeat(rng.normal(size=6), 20) * 0.5
    y = np.sin(2 * X[:, 0]) + drift + 0.05 * rng.normal(size=120)
    config = FitConfig(noise="run")
    model = fit_gp(basic_kernel(2, ard=True), X, y, config, runs=runs)
    if kind == "sparse":
        sparse = {"inducing": 30, "init": "greedy_variance", "optimize_inducing": False}
        model = fit_sparse(
            model.kernel_,
            X,
            y,
            config,
            {**sparse, "max_iter": 0, "jitter": 1e-6},
            runs=runs,
            run_term=model.run_term_,
        )
    meta, arrays = export_posterior(model)
    assert meta["noise"]["new_run_variance"] == pytest.approx(model.run_term_.new_run_variance)
    assert meta["noise"]["new_run_variance"] > 0
    Xt = rng.normal(size=(15, 2))
    mean, std = Posterior(meta, arrays).predict(Xt)
    want_mean, want_std = predict_gp(model, Xt)
    np.testing.assert_allclose(mean, want_mean, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(std, want_std, rtol=1e-6)


@pytest.mark.parametrize("kind", ["exact", "sparse"])
def test_the_validation_variance_travels_with_the_posterior(kind):
    """A final model's validation variance (target units) reaches a new run's predictive
    variance through the posterior's noise section; the mean is the fit's."""
    from dataclasses import replace

    from wheelgp.gp.fit import FitConfig, fit_gp, fit_sparse, predict_gp

    rng = np.random.default_rng(2)
    X = rng.normal(size=(80, 2))
    y = 3.0 * np.sin(2 * X[:, 0]) + 0.1 * rng.normal(size=80)
    model = fit_gp(basic_kernel(2, ard=True), X, y, FitConfig())
    if kind == "sparse":
        sparse = {"inducing": 20, "optimize_inducing": False, "max_iter": 0, "jitter": 1e-6}
        model = fit_sparse(model.kernel_, X, y, FitConfig(), sparse)
    own = export_posterior(model)[0]["noise"]["new_run_variance"]
    widened = replace(model, validation_variance=0.7)
    meta, arrays = export_posterior(widened)
    y_std = meta["target_scaling"]["std"]
    assert meta["noise"]["new_run_variance"] == pytest.approx(own + 0.7 / y_std**2)
    Xt = rng.normal(size=(15, 2))
    mean, std = Posterior(meta, arrays).predict(Xt)
    want_mean, want_std = predict_gp(widened, Xt)
    _, own_std = predict_gp(model, Xt)
    np.testing.assert_allclose(want_std**2, own_std**2 + 0.7, rtol=1e-10)
    np.testing.assert_allclose(mean, want_mean, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(std, want_std, rtol=1e-6)


def test_rank_gauss_equals_the_quantile_transformer_it_replaces():
    """The surrogate's own rank-Gauss map gives the fitted transformer's numbers exactly:
    ties, rows beyond the training range on both sides, and the training rows themselves."""
    from sklearn.preprocessing import QuantileTransformer

    from wheelgp.surrogate.posterior import rank_gauss

    rng = np.random.default_rng(4)
    X = np.column_stack([rng.normal(size=300), rng.integers(0, 5, 300), rng.exponential(size=300)])
    qt = QuantileTransformer(output_distribution="normal", n_quantiles=100).fit(X)
    new = np.vstack([X, rng.normal(scale=5, size=(50, 3)), [[-1e6, -3, -1], [1e6, 9, 50]]])
    expected = qt.transform(new)
    got = rank_gauss(new, qt.quantiles_, qt.references_)
    np.testing.assert_array_equal(got, expected)
    assert np.isfinite(got).all() and got.min() < -5 and got.max() > 5
    np.testing.assert_array_equal(rank_gauss(new[:1], qt.quantiles_, qt.references_), expected[:1])


def test_rank_gauss_with_tails_equals_the_pipeline_s_transform():
    """With the tails the surrogate's map is :class:`wheelgp.gp.fit.RankGauss`'s, bit for
    bit, inside the training range and beyond it on both sides."""
    from wheelgp.gp.fit import make_scaler
    from wheelgp.surrogate.posterior import rank_gauss

    rng = np.random.default_rng(5)
    X = np.column_stack([rng.normal(size=300), rng.integers(0, 5, 300), rng.exponential(size=300)])
    scaler = make_scaler("rank_gauss").fit(X)
    new = np.vstack([X, rng.normal(scale=5, size=(50, 3)), [[-1e6, -3, -1], [1e6, 9, 50]]])
    got = rank_gauss(new, scaler.quantiles_, scaler.references_, None, scaler.tail_scale_)
    np.testing.assert_array_equal(got, scaler.transform(new))
    assert got.max() > 1e5 and got.min() < -1e5  # no clip: a far row is far


def test_the_card_names_a_table_dataset_s_groups_not_runs(deployed):
    import copy

    from wheelgp.surrogate.build import surrogate_card

    surrogate = copy.copy(deployed[0])
    surrogate.meta = copy.deepcopy(surrogate.meta)
    surrogate.meta["test"] = {
        "n_runs": 12,
        "n_rows": 40,
        "level": 0.95,
        "metrics": [{"metric": "rmse", "value": 1.0, "low": 0.5, "high": 1.5}],
        "calibration": [{"nominal": 0.9, "value": 0.9, "low": 0.8, "high": 1.0}],
    }
    surrogate.meta["provenance"]["unit"] = "group"
    card = surrogate_card(surrogate, "results/tab/tab/surrogate")
    assert "validation groups" in card and "(12 test groups, 40 rows; 95 % by-group" in card
    assert "test runs" not in card and "validation runs" not in card
    surrogate.meta["provenance"].pop("unit")  # a run dataset's card (and an older folder's)
    assert "(12 test runs, 40 rows; 95 % by-run" in surrogate_card(surrogate, "s")


def test_bench_command_prints_every_figure(folder, capsys):
    """python -m bench.surrogate: load time, size, batch with and without the std (raw rows,
    GP alone), online median and p99, the variance's bound, the simulator line."""
    from bench import surrogate as bench

    path, _ = folder
    bench.main([str(path), "--rows", "1500", "--steps", "300"])
    out = capsys.readouterr().out
    for label in ("load time", "file size", "batch, raw rows", "batch, GP alone", "online step"):
        assert label in out
    assert out.count("steps/s with std") == 3 and "us median" in out and "us p99" in out
    assert "flops/row" in out and "no cost records" in out
