"""The AutoEmulate side-by-side benchmark: its data plumbing (no AutoEmulate needed), and
one tiny real fit where AutoEmulate is installed."""

import numpy as np
import pandas as pd
import pytest
from pipeline_result import FEATURES, RUNS, STEPS, write_repeat_dir

from bench.autoemulate import run
from bench.compare import comparison, repeat_inputs, report, training_rows
from wheelgp.gp.fit import subsample_rows


@pytest.fixture
def repeat_dir(tmp_path):
    return write_repeat_dir(tmp_path)


def test_the_inputs_are_the_pipelines_features_and_seeded_rows(repeat_dir):
    data = repeat_inputs(repeat_dir)
    assert data["features"] == FEATURES and data["methods"] == ["m1", "m2"]
    assert data["X_train"].shape == (RUNS * STEPS, 2) and data["seed"] == 7
    assert data["train_subsample"] == 50
    # the evaluation stage's own seeded subsample, and every row without a cap
    assert np.array_equal(training_rows(180, 50, 7), subsample_rows(180, 50, 7))
    assert len(training_rows(180, None, 7)) == 180


def test_run_fits_on_the_gp_rows_and_on_the_capped_rows_and_compares_by_run(repeat_dir):
    data = repeat_inputs(repeat_dir)
    seen = []

    def fake_fit(X, y, seed, log):
        seen.append((X.copy(), y.copy(), seed))
        slope = np.linalg.lstsq(X, y, rcond=None)[0]
        # an exact emulator on the big fit, a noisy one on the small fit
        noise = 0.0 if len(y) > 100 else 0.5

        def predict(X_new):
            mean = X_new @ slope + noise * np.sin(7 * X_new[:, 0])
            return mean, np.full(len(mean), 0.1 + noise)

        return predict, {"model": "FakeGP", "seconds": 0.0}

    table = run(repeat_dir, cap=120, log=lambda *_: None, fit=fake_fit)
    (X50, y50, seed50), (X120, _, _) = seen
    rows = subsample_rows(RUNS * STEPS, 50, 7)
    assert seed50 == 7 and np.array_equal(X50, data["X_train"][rows])
    assert np.array_equal(y50, data["y_train"][rows]) and len(X120) == 120
    own = table[table["reference"] == ""].set_index("entry")
    # the pipeline's final models and the SE-ARD peer, not the basic models or other peers
    assert list(own.index) == ["m1", "m2", "se_ard", "autoemulate_50", "autoemulate_120"]
    assert own.loc["autoemulate_50", "n_train"] == 50 and own.loc["m1", "n_train"] == 50
    assert own.loc["autoemulate_120", "chosen"] == "FakeGP"
    assert own.loc["autoemulate_120", "rmse"] == pytest.approx(0.0, abs=1e-9)
    diffs = table[table["entry"] == "autoemulate_120"].set_index("reference")
    assert set(diffs.index) == {"", "m1", "m2", "se_ard", "autoemulate_50"}
    assert diffs.loc["m1", "rmse_high"] < 0  # exact against an error of scale 1: better
    assert diffs.loc["m1", "rmse"] == pytest.approx(-own.loc["m1", "rmse"])
    text = report(table)
    assert "autoemulate_120" in text and "better" in text


def test_an_emulator_without_a_predictive_std_has_no_nlpd(repeat_dir):
    def fit_mean_only(X, y, seed, log):
        slope = np.linalg.lstsq(X, y, rcond=None)[0]
        return (lambda X_new: (X_new @ slope, np.full(len(X_new), np.nan))), {
            "model": "Ridge",
            "seconds": 0.0,
        }

    table = run(repeat_dir, log=lambda *_: None, fit=fit_mean_only)
    ae = table[table["entry"] == "autoemulate_50"]
    assert ae["nlpd"].isna().all() and ae["rmse"].notna().all()
    m1 = table[(table["entry"] == "m1") & (table["reference"] == "")]
    assert m1["nlpd"].notna().all()


def test_comparison_needs_the_same_test_rows_for_every_entry(repeat_dir):
    frame = pd.read_parquet(repeat_dir / "peers" / "predictions.parquet")
    short = pd.concat([frame[frame["model"] == "se_ard"], frame[frame["model"] == "hgb"][:-1]])
    with pytest.raises(ValueError, match="predicts other test rows"):
        comparison(short, {}, "autoemulate")


@pytest.mark.slow
def test_autoemulates_default_flow_on_a_small_problem():
    pytest.importorskip("autoemulate")
    from bench.autoemulate import fit_autoemulate

    rng = np.random.default_rng(0)
    X = rng.uniform(-1, 1, size=(80, 2))
    y = np.sin(3 * X[:, 0]) + X[:, 1]
    predict, info = fit_autoemulate(X, y, 0, log=lambda *_: None)
    mean, std = predict(X[:10])
    assert mean.shape == (10,) and info["model"]
    assert np.sqrt(np.mean((mean - y[:10]) ** 2)) < 0.5 * np.std(y)


def test_cached_predictions_are_scored_without_refitting(repeat_dir, tmp_path):
    def fit_once(X, y, seed, log):
        slope = np.linalg.lstsq(X, y, rcond=None)[0]
        return (lambda X_new: (X_new @ slope, np.full(len(X_new), 0.2))), {
            "model": "Once",
            "seconds": 1.5,
        }

    def fail(*args):
        raise AssertionError("refitted despite the cache")

    cache = tmp_path / "ae.parquet"
    first = run(repeat_dir, log=lambda *_: None, fit=fit_once, cache=cache)
    again = run(repeat_dir, log=lambda *_: None, fit=fail, cache=cache)
    pd.testing.assert_frame_equal(first, again)
    assert again.loc[again["entry"] == "autoemulate_50", "fit_seconds"].iloc[0] == 1.5
    # a cap the cache has no fit for: the fits run again
    with pytest.raises(AssertionError, match="refitted"):
        run(repeat_dir, cap=120, log=lambda *_: None, fit=fail, cache=cache)
