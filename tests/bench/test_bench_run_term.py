"""bench.run_term: the fit's learning curve with and without the run term, deployed."""

import json

import numpy as np
import pandas as pd
import pytest

from bench.run_term import run_term_curve


@pytest.fixture(scope="module")
def repeat_dir(tmp_path_factory):
    """A tiny split repeat: runs of 15 steps with a drifting residual and a clock input."""
    root = tmp_path_factory.mktemp("repeat_0")
    rng = np.random.default_rng(0)
    frames = {}
    for split, n_runs in (("train", 8), ("validation", 3), ("test", 3)):
        rows = []
        for r in range(n_runs):
            a, drift = rng.uniform(-1, 1), 0.0
            for t in range(15):
                drift = 0.9 * drift + 0.2 * rng.normal()
                b = rng.uniform(-1, 1)
                y = np.sin(2 * a) + b + drift + 0.05 * rng.normal()
                rows.append(
                    {"run_id": f"{split}_{r}", "step": t, "a": a, "b": b, "clock": t, "y": y}
                )
        frames[split] = pd.DataFrame(rows)
    (root / "split").mkdir()
    (root / "features").mkdir()
    for split, frame in frames.items():
        frame.to_parquet(root / "split" / f"{split}.parquet")
    chosen = {"features": ["a", "b", "clock"], "target": "y"}
    (root / "features" / "features.json").write_text(json.dumps(chosen))
    return root


@pytest.mark.slow
def test_deployed_fits_are_scored_beside_the_exact_ones(repeat_dir):
    table = run_term_curve(repeat_dir, rows=(60,), deploy=True, drop=["clock"], log=lambda m: None)
    got = table[["noise", "kind", "deploy"]].fillna("-").apply(tuple, axis=1).tolist()
    assert got == [
        ("run", "exact", "-"),
        ("run", "sparse", "block"),
        ("run", "sparse", "equiv"),
        ("white", "exact", "-"),
        ("white", "sparse", "white"),
    ]
    assert (table["status"] == "ok").all()
    assert np.isfinite(table["test_rmse"]).all() and np.isfinite(table["validation_nlpd"]).all()
    run = table[table["noise"] == "run"].set_index("deploy", drop=False)
    exact = run[run["kind"] == "exact"].iloc[0]
    # equiv: white posterior with the white noise plus the term's new-run variance
    equiv = run.loc["equiv"]
    added = exact["run_offset"] + exact["run_drift"]
    assert equiv["white_noise"] == pytest.approx(exact["white_noise"] + added, rel=1e-9)
    assert np.isnan(equiv["run_offset"])  # no run term in its posterior
    # block: the exact fit's run term in the posterior, its white noise unchanged
    block = run.loc["block"]
    assert block["run_drift"] == pytest.approx(exact["run_drift"], rel=1e-12)
    assert block["white_noise"] == pytest.approx(exact["white_noise"], rel=1e-12)


def test_an_unknown_dropped_column_is_named(repeat_dir):
    with pytest.raises(SystemExit, match="speed"):
        run_term_curve(repeat_dir, rows=(30,), drop=["speed"], log=lambda m: None)


def test_every_sparse_point_is_fitted_with_each_number_of_inducing_inputs(repeat_dir):
    table = run_term_curve(
        repeat_dir,
        rows=("all",),
        sparse_iter=(0, 3),
        noises=("white",),
        start=40,
        exact_limit=50,
        inducing=(8, 16),
        optimize_inducing=True,
        log=lambda m: None,
    )
    assert table[["sparse_iter", "inducing"]].values.tolist() == [[0, 8], [0, 16], [3, 8], [3, 16]]
    assert (table["kind"] == "sparse").all() and (table["status"] == "ok").all()
    assert np.isfinite(table["validation_rmse"]).all()
    # no iterations: the exact start's hyperparameters, whatever the inducing inputs
    unfitted = table[table["sparse_iter"] == 0]["white_noise"]
    assert unfitted.iloc[0] == pytest.approx(unfitted.iloc[1], rel=1e-12)


def test_each_point_is_compared_with_the_fewest_rows_of_its_noise_model(repeat_dir):
    table = run_term_curve(repeat_dir, rows=(30, 60, "all"), noises=("white",), log=lambda m: None)
    assert table["rows"].tolist() == [30, 60, 120] and (table["status"] == "ok").all()
    first = table.iloc[0]
    assert np.isnan(first["d_validation_rmse"])  # the reference itself
    for _, row in table.iloc[1:].iterrows():
        for split in ("validation", "test"):
            for metric in ("rmse", "nlpd"):
                d = f"d_{split}_{metric}"
                # the paired difference's point value is the difference of the two scores
                expected = row[f"{split}_{metric}"] - first[f"{split}_{metric}"]
                assert row[d] == pytest.approx(expected, abs=1e-9)
                assert row[f"{d}_low"] <= row[d] <= row[f"{d}_high"]
