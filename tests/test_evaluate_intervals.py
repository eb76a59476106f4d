"""By-run bootstrap intervals: whole runs resampled, paired differences, seeded and cheap."""

import numpy as np
import pandas as pd
import pytest

from wheelgp.evaluate.compare import bootstrap_weights
from wheelgp.evaluate.intervals import (
    RunBootstrap,
    bootstrap_from_predictions,
    difference_intervals,
    metric_intervals,
)
from wheelgp.evaluate.metrics import regression_metrics


def runs_data(n_runs=12, rows=1, seed=0):
    """Per run one error level (hard and easy runs), repeated ``rows`` times within the run."""
    rng = np.random.default_rng(seed)
    y = rng.normal(size=n_runs)
    mean = y + rng.normal(scale=rng.uniform(0.2, 2.0, n_runs))
    std = rng.uniform(0.5, 1.5, n_runs)
    run_id = [f"run_{i:03d}" for i in range(n_runs)]
    return tuple(np.repeat(np.asarray(a), rows) for a in (y, mean, std, run_id))


def test_rows_repeated_within_a_run_give_the_interval_of_one_row_per_run():
    one = metric_intervals(*runs_data(rows=1))
    many = metric_intervals(*runs_data(rows=40))
    # a row-wise bootstrap would see 40x the rows and give far narrower intervals
    pd.testing.assert_frame_equal(one, many, rtol=1e-9)


def test_intervals_are_wide_when_runs_differ_even_with_many_rows_per_run():
    y, mean, std, run_id = runs_data(rows=100)
    rmse = metric_intervals(y, mean, std, run_id).set_index("metric").loc["rmse"]
    assert rmse["high"] - rmse["low"] > 0.2 * rmse["value"]


def test_a_model_against_itself_differs_by_exactly_zero():
    y, mean, std, run_id = runs_data(rows=5)
    diff = difference_intervals(y, (mean, std), (mean, std), run_id)
    assert (diff[["value", "low", "high"]].to_numpy() == 0.0).all()
    assert not diff["beats"].any()


def test_point_values_are_the_metrics_on_all_rows():
    y, mean, std, run_id = runs_data(rows=3)
    intervals = metric_intervals(y, mean, std, run_id).set_index("metric")["value"]
    for metric, value in regression_metrics(y, mean, std).items():
        assert intervals[metric] == pytest.approx(value, rel=1e-12)


def test_a_model_better_on_every_run_beats_one_whose_marginal_intervals_overlap():
    y, mean, std, run_id = runs_data(n_runs=20, rows=4)
    better = y + 0.9 * (mean - y)  # 10 % less error on every run
    boot = RunBootstrap(y, run_id).add("worse", mean, std).add("better", better, std)
    worse_rmse = boot.intervals("worse").set_index("metric").loc["rmse"]
    better_rmse = boot.intervals("better").set_index("metric").loc["rmse"]
    assert better_rmse["high"] > worse_rmse["low"]  # marginal intervals overlap
    diff = boot.difference("better", "worse").set_index("metric")
    assert diff.loc["rmse", "high"] < 0 and diff.loc["rmse", "beats"]


def test_the_same_seed_gives_the_same_interval_and_another_seed_another():
    data = runs_data(rows=2)
    a, b = metric_intervals(*data, seed=3), metric_intervals(*data, seed=3)
    c = metric_intervals(*data, seed=4)
    pd.testing.assert_frame_equal(a, b)
    assert not np.allclose(a["low"], c["low"])


def test_each_resample_draws_as_many_runs_as_there_are():
    weights = bootstrap_weights(7, 500, seed=1)
    assert weights.shape == (500, 7) and (weights.sum(axis=1) == 7).all()


def test_one_test_run_gives_no_interval():
    y, mean, std, _ = runs_data(n_runs=3, rows=5)
    intervals = metric_intervals(y, mean, std, ["run_0"] * len(y))
    assert intervals["low"].isna().all() and intervals["high"].isna().all()
    assert intervals["value"].notna().all()


def test_coverage_is_reported_at_every_nominal_level():
    y, mean, std, run_id = runs_data(rows=2)
    metrics = set(metric_intervals(y, mean, std, run_id)["metric"])
    assert {"coverage50", "coverage80", "coverage90", "coverage95", "coverage99"} <= metrics


def predictions(models, y, mean, std, run_id):
    return pd.concat(
        [
            pd.DataFrame(
                dict(model=m, run_id=run_id, step=np.arange(len(y)), y=y, mean=mean, std=std)
            )
            for m in models
        ],
        ignore_index=True,
    )


def test_prediction_tables_of_models_must_cover_the_same_rows():
    y, mean, std, run_id = runs_data(rows=2)
    table = predictions(["a", "b"], y, mean, std, run_id)
    assert bootstrap_from_predictions(table).n_runs == 12
    with pytest.raises(ValueError, match="'b' has other test targets"):
        bootstrap_from_predictions(table.assign(y=np.where(table["model"] == "b", 0.0, table["y"])))
    with pytest.raises(ValueError, match="'b' predicts other test rows"):
        bootstrap_from_predictions(table.iloc[:-1])
