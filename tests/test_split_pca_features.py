"""Split by run, PCA on the training runs only, feature filtering with reasons."""

import numpy as np
import pandas as pd
import pytest
from threadpoolctl import threadpool_limits

from wheelgp.features import choose_alternatives, positional_statistics, select_features
from wheelgp.pca import PCAModel, components_for_threshold, fit_pca
from wheelgp.split import SplitError, repeat_seed, split_by_run, split_counts

THESIS = {"train": 0.7, "validation": 0.2, "test": 0.1}


@pytest.mark.parametrize(
    "n, expected",
    [(3, (1, 1, 1)), (10, (7, 2, 1)), (200, (140, 40, 20)), (11, (8, 2, 1)), (57, (40, 11, 6))],
)
def test_split_counts_are_exact_to_the_run(n, expected):
    counts = split_counts(n, THESIS)
    assert tuple(counts.values()) == expected
    assert sum(counts.values()) == n


def test_too_few_runs_for_a_split_is_an_error():
    with pytest.raises(
        SplitError, match=r"split: 2 run\(s\); a 70%/20%/10% split by run needs at least 3"
    ):
        split_counts(2, THESIS)


def test_no_run_is_in_two_sets_and_every_run_is_assigned():
    ids = [f"run_{i:04d}" for i in range(53)]
    table = split_by_run(np.repeat(ids, 151), THESIS, seed=3)
    assert table["run_id"].is_unique
    assert sorted(table["run_id"]) == ids
    assert table["split"].value_counts().to_dict() == split_counts(53, THESIS)


def test_split_is_seeded_and_order_independent():
    ids = [f"run_{i:04d}" for i in range(30)]
    a = split_by_run(ids, THESIS, seed=1)
    b = split_by_run(list(reversed(ids)), THESIS, seed=1)
    c = split_by_run(ids, THESIS, seed=2)
    pd.testing.assert_frame_equal(a, b)
    assert not a["split"].equals(c["split"])


def test_repeat_zero_is_the_configured_seed_so_one_repeat_is_the_single_split():
    ids = [f"run_{i:04d}" for i in range(40)]
    assert repeat_seed(42, 0) == 42
    pd.testing.assert_frame_equal(
        split_by_run(ids, THESIS, repeat_seed(42, 0)), split_by_run(ids, THESIS, seed=42)
    )


def test_later_repeats_get_distinct_seeds_and_distinct_test_runs():
    seeds = [repeat_seed(42, r) for r in range(20)]
    assert len(set(seeds)) == 20
    assert seeds[1:3] == [4091952314, 233227757]  # fixed by numpy's SeedSequence, not by K
    ids = [f"run_{i:04d}" for i in range(40)]
    test_sets = {
        frozenset(t.loc[t["split"] == "test", "run_id"])
        for t in (split_by_run(ids, THESIS, s) for s in seeds[:5])
    }
    assert len(test_sets) == 5


def test_a_negative_repeat_is_an_error():
    with pytest.raises(SplitError, match="repeat must be >= 0"):
        repeat_seed(42, -1)


def test_components_for_threshold():
    ratio = np.array([0.5, 0.3, 0.15, 0.05])
    assert components_for_threshold(ratio, 0.8) == 2
    assert components_for_threshold(ratio, 0.81) == 3
    assert components_for_threshold(ratio, 1.0) == 4


def test_pca_is_fitted_on_the_training_rows_only():
    rng = np.random.default_rng(0)
    train = pd.DataFrame(rng.normal(size=(500, 3)) * [1.0, 2.0, 3.0], columns=list("abc"))
    shifted = train + 100.0  # a validation set far from the training mean
    model = fit_pca(train, list("abc"), 0.8)
    np.testing.assert_allclose(model.mean, train.mean().to_numpy())
    # Training scores are centred; the shifted set keeps its offset instead of being re-centred.
    assert np.abs(model.transform(train, keep=3).mean()).max() < 1e-10
    assert np.abs(model.transform(shifted, keep=3).mean()).max() > 1.0
    refit = fit_pca(pd.concat([train, shifted]), list("abc"), 0.8)
    assert not np.allclose(refit.mean, model.mean)


def test_near_zero_variance_and_leaks_are_dropped_with_reasons():
    rng = np.random.default_rng(1)
    table = pd.DataFrame(
        {
            "run_id": "r",
            "step": range(200),
            "force_x": rng.normal(size=200),
            "torque_y": rng.normal(size=200),
            "coordinate_y": np.zeros(200),
            "coordinate_z": 0.12 + rng.normal(scale=0.001, size=200),
            "velocity_x": rng.normal(size=200),
        }
    )
    chosen = select_features(table, "force_x", near_zero_std=0.005, leak_columns=["torque_y"])
    assert chosen.features == ["velocity_x"]
    reasons = chosen.reasons.set_index("column")["reason"]
    assert reasons["force_x"] == "target"
    assert reasons["torque_y"].startswith("leaks the target")
    assert reasons["coordinate_y"].startswith("near-zero variance")
    assert reasons["coordinate_z"].startswith("near-zero variance")


def test_correlated_duplicate_feature_is_dropped_when_asked():
    rng = np.random.default_rng(2)
    x = rng.normal(size=300)
    table = pd.DataFrame(
        {"a": x, "b": 2 * x + 1e-3 * rng.normal(size=300), "c": rng.normal(size=300), "y": x}
    )
    chosen = select_features(table, "y", max_abs_correlation=0.99)
    assert chosen.features == ["a", "c"]
    assert "with a" in chosen.reasons.set_index("column").loc["b", "reason"]


def _alternatives_table(seed=3, runs=30, rows=40):
    """Runs where y depends on a hidden state that alternative 'good' carries and 'ref' does not."""
    rng = np.random.default_rng(seed)
    n = runs * rows
    x, hidden = rng.normal(size=n), rng.normal(size=n)
    return pd.DataFrame(
        {
            "run_id": np.repeat([f"r{i}" for i in range(runs)], rows),
            "step": np.tile(np.arange(rows), runs),
            "x": x,
            "ref": hidden + rng.normal(scale=1.0, size=n),
            "same": hidden + rng.normal(scale=1.0, size=n),
            "good": hidden + rng.normal(scale=0.05, size=n),
            "y": np.sin(x) + hidden,
        }
    )


@pytest.mark.slow
def test_a_significantly_better_alternative_replaces_the_reference():
    table = _alternatives_table()
    chosen = select_features(table, "y")
    with threadpool_limits(1):  # the trees' OpenMP threads crawl on a busy machine
        chosen = choose_alternatives(table, chosen, {"hidden": ["ref", "same", "good"]})
    assert chosen.features == ["x", "good"]
    reasons = chosen.reasons.set_index("column")
    assert not reasons.loc["ref", "kept"] and not reasons.loc["same", "kept"]
    assert "significantly better" in reasons.loc["good", "reason"]
    assert "good kept" in reasons.loc["ref", "reason"]


@pytest.mark.slow
def test_an_alternative_no_better_than_the_reference_leaves_it():
    table = _alternatives_table().drop(columns="good")
    with threadpool_limits(1):
        chosen = choose_alternatives(
            table, select_features(table, "y"), {"hidden": ["ref", "same"]}
        )
    assert chosen.features == ["x", "ref"]  # 'same' is the reference again, with other noise
    assert "the reference" in chosen.reasons.set_index("column").loc["ref", "reason"]


def test_positional_statistics_match_pandas():
    table = pd.DataFrame({"run_id": "r", "step": range(5), "x": [1.0, 2.0, 3.0, 4.0, 10.0]})
    stats = positional_statistics(table).set_index("column").loc["x"]
    assert stats["mean"] == 4.0 and stats["median"] == 3.0 and stats["max"] == 10.0
    assert stats["std"] == pytest.approx(np.std([1, 2, 3, 4, 10], ddof=1))


def test_pca_json_round_trip_transforms_identically():
    from sklearn.decomposition import PCA

    rng = np.random.default_rng(4)
    train = pd.DataFrame(rng.normal(size=(300, 4)) @ rng.normal(size=(4, 4)), columns=list("abcd"))
    model = fit_pca(train, list("abcd"), 0.9)
    again = PCAModel.from_json(model.to_json())
    pd.testing.assert_frame_equal(model.transform(train), again.transform(train))
    standardised = (train - train.mean()) / train.std(ddof=0)
    reference = PCA(svd_solver="full").fit(standardised).transform(standardised)
    np.testing.assert_allclose(model.transform(train, keep=4).to_numpy(), reference, atol=1e-10)


def test_include_keeps_only_the_named_columns_and_the_other_rules_still_apply():
    rng = np.random.default_rng(3)
    table = pd.DataFrame(
        {
            "y": rng.normal(size=100),
            "a": rng.normal(size=100),
            "b": rng.normal(size=100),
            "flat": np.zeros(100),
            "c": rng.normal(size=100),
        }
    )
    chosen = select_features(table, "y", include=["a", "flat", "c"], exclude=["c"])
    assert chosen.features == ["a"]
    reasons = chosen.reasons.set_index("column")["reason"]
    assert reasons["b"] == "not in features.include"
    assert reasons["c"] == "in features.exclude"
    assert reasons["flat"].startswith("near-zero variance")
    with pytest.raises(ValueError, match="features.include names 'd', not a column"):
        select_features(table, "y", include=["a", "d"])
