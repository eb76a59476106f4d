"""The real-data benchmark's protocol: splits, the hand-built kernel, scores and verdicts."""

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from bench import real


def test_a_series_is_extrapolated_and_a_table_cross_validated():
    ((train, test),) = real.splits("co2", 100, 5, 0)
    assert list(test) == list(range(90, 100)) and list(train) == list(range(90))
    folds = real.splits("diabetes", 103, 5, 0)
    tested = np.concatenate([t for _, t in folds])
    assert len(folds) == 5 and sorted(tested) == list(range(103))
    for train, test in folds:
        assert not set(train) & set(test) and len(train) + len(test) == 103
    assert [list(t) for _, t in real.splits("diabetes", 103, 5, 0)] == [list(t) for _, t in folds]


def test_the_rasmussen_williams_kernel_is_a_covariance_on_years():
    years = np.linspace(1958, 2001, 200)[:, None]
    gram = real.rasmussen_co2_kernel()(years)
    assert np.linalg.eigvalsh(gram).min() >= -1e-8 * np.trace(gram)


def test_models_are_scored_out_of_fold_against_the_plain_gp():
    X, y = real.load("diabetes")
    with threadpool_limits(limits=1):
        rows, predictions = real.run_data_set(
            "diabetes", [], folds=2, data=(X[:80], y[:80]), log=lambda *_: None
        )
    models = [r["model"] for r in rows]
    assert models == ["plain GP", "hgb", "ridge"]
    for row in rows:
        assert row["status"] == "ok"
        mean, std = predictions[row["model"]]
        assert np.all(np.isfinite(mean)) and np.all(std > 0)
        assert row["smse"] == pytest.approx(row["mse"] / np.var(y[:80]))
    ridge = rows[2]
    assert ridge["rmse_vs_plain_low"] <= ridge["rmse_vs_plain"] <= ridge["rmse_vs_plain_high"]
    assert real.verdict({"rmse_vs_plain_low": -2.0, "rmse_vs_plain_high": -1.0}) == "RMSE lower"
    assert real.verdict({"nlpd_vs_plain_low": -1.0, "nlpd_vs_plain_high": 1.0}) == (
        "NLPD not resolved"
    )


def test_an_unknown_data_set_is_named():
    with pytest.raises(ValueError, match="unknown data set 'mnist'"):
        real.load("mnist")
