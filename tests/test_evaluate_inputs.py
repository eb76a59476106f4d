"""Derived vs thesis inputs: the side-by-side comparison and its paired by-run intervals."""

import numpy as np
import pandas as pd
import pytest
from threadpoolctl import threadpool_limits

from wheelgp.evaluate.inputs import (
    best_method,
    compare_inputs,
    inputs_markdown_frame,
    inputs_table,
    thesis_columns,
    time_series_runs,
)
from wheelgp.evaluate.peers import evaluate_peers


def predictions(errors, runs=6, rows=10, std=1.0):
    frame = pd.DataFrame(
        {
            "run_id": np.repeat([f"run_{i}" for i in range(runs)], rows),
            "step": np.tile(np.arange(rows), runs),
        }
    )
    rng = np.random.default_rng(0)
    frame["y"] = rng.normal(size=len(frame))
    frame["mean"] = frame["y"] + errors
    frame["std"] = std
    return frame


def test_thesis_columns_are_the_features_without_the_derived_ones():
    features = ["velocity_x", "slip", "gravity_x", "slip_mean30"]
    assert thesis_columns(features, ["slip", "slip_mean30", "sinkage"]) == [
        "velocity_x",
        "gravity_x",
    ]


def test_best_method_is_chosen_on_validation_rmse_of_the_final_models_choice():
    fitted = {
        "a": {
            "chosen": {"n_restarts": 1},
            "tuning": [
                {"n_restarts": 0, "validation_rmse": 1.0},
                {"n_restarts": 1, "validation_rmse": 3.0},
            ],
        },
        "b": {"chosen": {"n_restarts": 0}, "tuning": [{"n_restarts": 0, "validation_rmse": 2.0}]},
    }
    assert best_method(fitted) == "b"  # a's 1.0 belongs to a candidate it did not choose


def _difference(derived, thesis, metric):
    """(value, low, high) of ``metric``'s derived - thesis difference for model hgb."""
    frame = pd.concat(
        [derived.assign(inputs="derived", model="hgb"), thesis.assign(inputs="thesis", model="hgb")]
    )
    row = inputs_table(frame).set_index(["model", "inputs"]).loc[("hgb", "derived")]
    return tuple(row[f"{metric}_vs_thesis{s}"] for s in ("", "_low", "_high"))


def test_a_model_against_itself_differs_by_exactly_zero():
    frame = predictions(np.random.default_rng(1).normal(size=60))
    for metric in ("rmse", "nlpd"):
        value, low, high = _difference(frame, frame, metric)
        assert value == low == high == 0.0


def test_a_uniformly_better_model_has_an_interval_below_zero():
    rng = np.random.default_rng(2)
    worse = predictions(rng.normal(scale=2.0, size=60), std=2.0)
    better = worse.copy()
    better["mean"] = better["y"] + 0.5 * (worse["mean"] - worse["y"])
    better["std"] = 1.0
    assert _difference(better, worse, "rmse")[2] < 0
    assert _difference(better, worse, "nlpd")[2] < 0


def test_the_bootstrap_resamples_runs_not_rows():
    # one run carries all the error: resampling runs makes the interval wide,
    # which resampling rows (60 nearly independent draws) would not
    errors = np.zeros(60)
    errors[:10] = 3.0
    _, low, high = _difference(predictions(errors), predictions(np.zeros(60)), "rmse")
    assert low == pytest.approx(0.0, abs=1e-12)  # some resamples leave the bad run out
    assert high > 1.5


def test_table_marks_derived_better_only_when_both_intervals_exclude_zero():
    rng = np.random.default_rng(3)
    thesis = predictions(rng.normal(scale=2.0, size=60), std=2.0)
    derived = thesis.copy()
    derived["mean"] = derived["y"] + 0.2 * (thesis["mean"] - thesis["y"])
    derived["std"] = 0.4
    frame = pd.concat(
        [
            thesis.assign(inputs="thesis", model="hgb"),
            derived.assign(inputs="derived", model="hgb"),
            derived.assign(inputs="derived", model="best_search"),
        ]
    )
    table = inputs_table(frame).set_index(["model", "inputs"])
    assert table.loc[("hgb", "derived"), "derived_better"] == "yes"
    assert pd.isna(table.loc[("best_search", "derived"), "rmse_vs_thesis"])
    assert table.loc[("hgb", "thesis"), "rmse"] > table.loc[("hgb", "derived"), "rmse"]
    for metric in ("rmse", "r2", "nlpd", "coverage95"):  # every metric with its interval
        row = table.loc[("hgb", "derived")]
        assert row[f"{metric}_low"] <= row[metric] <= row[f"{metric}_high"]
    shown = inputs_markdown_frame(table.reset_index()).set_index(["model", "inputs"])
    assert shown.loc[("hgb", "derived"), "rmse"].count("[") == 1
    assert shown.loc[("best_search", "derived"), "rmse_vs_thesis"] == ""


def test_time_series_runs_span_calm_to_wild():
    frame = predictions(np.zeros(60))
    frame["y"] = frame["y"] * np.repeat([1, 5, 2, 9, 3, 4], 10)
    assert time_series_runs(frame) == ["run_0", "run_4", "run_3"]


def splits():
    rng = np.random.default_rng(4)

    def split(runs):
        n = runs * 20
        frame = pd.DataFrame(
            {
                "run_id": np.repeat([f"r{i}" for i in range(runs)], 20),
                "step": np.tile(np.arange(20), runs),
                "a": rng.normal(size=n),
                "slip": rng.uniform(-1, 1, size=n),
            }
        )
        frame["force_x"] = frame["a"] + 3 * np.tanh(3 * frame["slip"])
        return frame

    return split(5), split(2), split(2)


SMALL = {"train_subsample": 50, "peers": {"hgb_max_iter": 10}}


def test_compare_inputs_fits_both_input_sets_on_the_same_test_rows():

    train, validation, test = splits()
    with threadpool_limits(1):  # the trees' OpenMP threads crawl on a busy machine
        out = compare_inputs(train, validation, test, ["a", "slip"], ["a"], "force_x", SMALL)
        *_, peers = evaluate_peers(
            train, validation, test, ["a"], "force_x", SMALL, return_predictions=True
        )
    for model in ("hgb", "se_ard"):  # the same models as the evaluation's peers
        thesis = out[(out["inputs"] == "thesis") & (out["model"] == model)]
        np.testing.assert_allclose(thesis["mean"], peers[model][0])
        np.testing.assert_allclose(thesis["std"], peers[model][1])
    assert set(out.groupby(["inputs", "model"]).groups) == {
        (i, m) for i in ("derived", "thesis") for m in ("basic", "se_ard", "hgb")
    }
    table = inputs_table(out).set_index(["model", "inputs"])
    assert table.loc[("se_ard", "derived"), "r2"] > 0.9 > table.loc[("se_ard", "thesis"), "r2"]


def test_compare_inputs_takes_the_derived_peers_from_the_evaluations_predictions():
    train, validation, test = splits()
    peers = pd.concat(
        [
            test[["run_id", "step"]].assign(model=m, mean=float(i), std=1.0 + i)
            for i, m in enumerate(("hgb", "se_ard", "linear"))
        ]
    ).iloc[::-1]  # another row order than the test split's
    with threadpool_limits(1):
        out = compare_inputs(
            train,
            validation,
            test,
            ["a", "slip"],
            ["a"],
            "force_x",
            SMALL,
            peer_predictions=peers,
        )
    derived = out[out["inputs"] == "derived"].set_index("model")
    assert derived.loc["hgb", "mean"].tolist() == [0.0] * len(test)
    assert derived.loc["se_ard", "std"].tolist() == [2.0] * len(test)
    assert derived.loc["hgb", "run_id"].tolist() == test["run_id"].tolist()
    assert "linear" not in derived.index


def test_above_the_exact_row_limit_both_sides_are_the_sparse_models_the_evaluation_reports():
    train, validation, test = splits()  # 100 training rows
    settings = {**SMALL, "sparse": {"exact_row_limit": 60, "inducing": 20}}
    with threadpool_limits(1):
        out = compare_inputs(train, validation, test, ["a", "slip"], ["a"], "force_x", settings)
        *_, peers = evaluate_peers(
            train, validation, test, ["a"], "force_x", settings, return_predictions=True
        )
    thesis = out[(out["inputs"] == "thesis") & (out["model"] == "se_ard")]
    np.testing.assert_allclose(thesis["mean"], peers["se_ard"][0])  # sparse, every row
    assert not np.allclose(thesis["mean"], peers["se_ard_exact"][0])


def test_best_search_is_the_evaluations_final_model_not_a_refit():
    train, validation, test = splits()
    final = pd.concat(
        [
            test[["run_id", "step"]].assign(model=m, mean=float(i), std=1.0 + i)
            for i, m in enumerate(("basic", "found", "final"))
        ]
    ).sample(frac=1.0, random_state=0)  # another row order than the test split's
    with threadpool_limits(1):
        out = compare_inputs(
            train, validation, test, ["a", "slip"], ["a"], "force_x", SMALL,
            best_predictions=final,
        )  # fmt: skip
    best = out[out["model"] == "best_search"]
    assert set(best["inputs"]) == {"derived"}  # the thesis inputs' searches are not run
    assert best["mean"].tolist() == [2.0] * len(test)
    assert best["std"].tolist() == [3.0] * len(test)
    assert best["run_id"].tolist() == test["run_id"].tolist()
    assert best["step"].tolist() == test["step"].tolist()
    partial = final.reset_index(drop=True)
    partial = partial.drop(partial.index[partial["model"] == "final"][0])
    with pytest.raises(ValueError, match=r"predictions of 'final' miss test row"):
        compare_inputs(
            train, validation, test, ["a", "slip"], ["a"], "force_x", SMALL,
            best_predictions=partial,
        )  # fmt: skip
