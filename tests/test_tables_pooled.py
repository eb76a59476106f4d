"""Comparisons pooled over split repeats: a stratified by-run bootstrap (repeats are strata)."""

import numpy as np
import pandas as pd
import pytest

from wheelgp.evaluate.intervals import RunBootstrap, pooled_difference
from wheelgp.tables import overall_table
from wheelgp.tables.evaluation import (
    difference_word,
    pooled_best_peer,
    pooled_markdown,
    pooled_table,
    predictions_of_split,
    split_bootstraps,
)

ROWS = 20
#: one fixed standard-normal error per row, the same in every run (errors are its multiples)
Z = np.random.default_rng(3).normal(size=ROWS)
Z = Z / np.sqrt(np.mean(Z**2))  # each run's RMSE is exactly its scale


def split_bootstrap(reference_scales, model_scales, repeat, resamples=2000):
    """One split: each run's RMSE is its scale; std 1 for both models."""
    runs = len(reference_scales)
    run_id = np.repeat([f"r{repeat}_{i:02d}" for i in range(runs)], ROWS)
    y = np.zeros(runs * ROWS)
    boot = RunBootstrap(y, run_id, resamples, seed=0)
    for name, scales in (("reference", reference_scales), ("model", model_scales)):
        boot.add(name, np.repeat(scales, ROWS) * np.tile(Z, runs), np.ones_like(y))
    return boot


#: per-run RMSE differences of one split: mean -0.2, sd 0.36 (the same pattern in each split)
STEPS = np.array([-0.65, -0.55, -0.45, 0.05, 0.15, 0.25])
BASE = np.full(len(STEPS), 2.0)


def test_one_split_pooled_is_the_splits_own_difference():
    boot = split_bootstrap(BASE, BASE + STEPS, 0)
    pooled = pooled_difference([boot], "model", "reference").set_index("metric")
    single = boot.difference("model", "reference").set_index("metric")
    pd.testing.assert_frame_equal(pooled[["value", "low", "high", "beats"]], single)
    assert (pooled["strata"] == 1).all()


def test_a_small_steady_gain_is_resolved_pooled_and_in_no_single_split():
    boots = [split_bootstrap(BASE, BASE + np.roll(STEPS, r), r) for r in range(5)]
    for boot in boots:
        d = boot.difference("model", "reference").set_index("metric")
        assert d.loc["rmse", "low"] < 0 < d.loc["rmse", "high"]  # level in every split
        assert d.loc["nlpd", "low"] < 0 < d.loc["nlpd", "high"]
    pooled = pooled_difference(boots, "model", "reference").set_index("metric")
    assert pooled.loc["rmse", "high"] < 0 and pooled.loc["rmse", "beats"]
    assert pooled.loc["nlpd", "high"] < 0 and not pooled.loc["nlpd", "worse"]
    singles = [b.difference("model", "reference").set_index("metric") for b in boots]
    assert pooled.loc["rmse", "value"] == pytest.approx(
        np.mean([d.loc["rmse", "value"] for d in singles])
    )
    # the same gain with its sign turned: resolved as worse
    worse = pooled_difference(boots, "reference", "model").set_index("metric")
    assert worse.loc["rmse", "low"] > 0 and worse.loc["rmse", "worse"]


def test_run_differences_centred_on_zero_pool_to_level():
    centred = STEPS - STEPS.mean()
    boots = [split_bootstrap(BASE, BASE + np.roll(centred, r), r) for r in range(5)]
    pooled = pooled_difference(boots, "model", "reference").set_index("metric")
    for metric in ("rmse", "nlpd"):
        assert pooled.loc[metric, "low"] < 0 < pooled.loc[metric, "high"]
        assert not pooled.loc[metric, "beats"] and not pooled.loc[metric, "worse"]


def test_gains_in_some_splits_and_equal_losses_in_others_pool_to_level():
    # every split on its own resolves its RMSE difference, two one way and two the other
    spread = 0.3 * (STEPS - STEPS.mean())
    gain, loss = BASE - 0.4 + spread, BASE + 0.4 + spread
    boots = [split_bootstrap(BASE, scales, r) for r, scales in enumerate([gain, loss, gain, loss])]
    words = []
    for boot in boots:
        d = boot.difference("model", "reference").set_index("metric")
        words.append(difference_word(d.loc["rmse", "low"], d.loc["rmse", "high"]))
    assert words == ["better", "worse", "better", "worse"]
    pooled = pooled_difference(boots, "model", "reference").set_index("metric")
    assert pooled.loc["rmse", "low"] < 0 < pooled.loc["rmse", "high"]
    assert not pooled.loc["rmse", "beats"] and not pooled.loc["rmse", "worse"]


def test_strata_are_resampled_independently():
    # two splits with the same number of runs: the second draws its own run weights
    a, b = (split_bootstrap(BASE, BASE + STEPS, r) for r in range(2))
    pooled = pooled_difference([a, b], "model", "reference").set_index("metric")
    # identical strata resampled with identical weights would keep the single split's width
    single = a.difference("model", "reference").set_index("metric")
    assert pooled.loc["rmse", "value"] == pytest.approx(single.loc["rmse", "value"])
    width = pooled.loc["rmse", "high"] - pooled.loc["rmse", "low"]
    assert width < 0.85 * (single.loc["rmse", "high"] - single.loc["rmse", "low"])


def test_a_stratum_with_one_run_gives_no_interval_and_mismatches_are_named():
    boots = [split_bootstrap(BASE, BASE + STEPS, 0), split_bootstrap([2.0], [1.0], 1)]
    pooled = pooled_difference(boots, "model", "reference").set_index("metric")
    assert np.isnan(pooled.loc["rmse", "low"]) and not pooled.loc["rmse", "beats"]
    with pytest.raises(ValueError, match="stratum 0 has no model .other."):
        pooled_difference(boots[:1] + boots[:1], "model", "other")
    with pytest.raises(ValueError, match="different numbers of resamples"):
        pooled_difference(
            [boots[0], split_bootstrap(BASE, BASE, 1, resamples=500)], "model", "reference"
        )


# --- the pooled table over per-repeat overall tables -------------------------------------------


def repeat_predictions(repeat, final_scales, split="test"):
    """Predictions of one repeat in the evaluation stage's layout (basic, final, peers)."""
    n_runs = len(final_scales)
    runs = [f"s{split}_{repeat}_{i}" for i in range(n_runs)]
    run_id = np.repeat(runs, ROWS)
    steps = np.tile(np.arange(ROWS), n_runs)

    def frame(model, scales, **labels):
        mean = np.repeat(scales, ROWS) * np.tile(Z, n_runs)
        return pd.DataFrame(
            dict(model=model, run_id=run_id, step=steps, y=0.0, mean=mean, std=1.0, **labels)
        ).assign(dataset="scm", repeat=repeat)

    gp = pd.concat(
        [
            frame("basic", np.full(n_runs, 3.0), method="m"),
            frame("final", np.asarray(final_scales), method="m"),
        ]
    )
    peers = pd.concat(
        [frame("se_ard", np.full(n_runs, 2.0)), frame("hgb", np.full(n_runs, 2.5))],
        ignore_index=True,
    )
    return gp, peers


def repeat_results():
    gp = pd.DataFrame(
        dict(dataset="scm", method="m", model=["basic", "final"], status="ok", n_train=600)
    )
    peers = pd.DataFrame(dict(dataset="scm", model=["se_ard", "hgb"], status="ok", n_train=600))
    return gp, peers


def repeats_of(final_scales, split="test"):
    tables, boots = {}, {}
    for repeat, scales in enumerate(final_scales):
        gp_pred, peer_pred = repeat_predictions(repeat, scales, split)
        gp, peers = repeat_results()
        table, boots[repeat] = overall_table(
            gp, peers, gp_pred.drop(columns="repeat"), peer_pred.drop(columns="repeat")
        )
        tables[repeat] = table
    return tables, boots


def test_pooled_table_with_one_repeat_repeats_the_overall_tables_differences():
    tables, boots = repeats_of([BASE + STEPS])
    pooled = pooled_table(tables, boots)
    table = tables[0].set_index("entry")
    row = pooled[(pooled["entry"] == "m") & (pooled["reference"] == "se_ard")].iloc[0]
    for metric in ("rmse", "nlpd"):
        for suffix in ("", "_low", "_high"):
            assert row[f"{metric}{suffix}"] == table.loc["m", f"{metric}_vs_se_ard{suffix}"]
    assert row["rmse_verdict"] == "level" and row["rmse_splits"] == "0 better, 0 worse, 1 level"
    # every pair the overall table compares, and no entry against itself
    pairs = set(zip(pooled["entry"], pooled["reference_entry"], strict=True))
    assert {("m", "basic"), ("m", "se_ard"), ("hgb", "se_ard"), ("se_ard", "basic")} <= pairs
    # the best peer (se_ard, 2.0 against hgb's 2.5) is a reference of its own, as in the table
    assert set(pooled["reference"]) == {"basic", "se_ard", "best_peer"}
    assert not any(e == r for e, r in pairs)
    assert set(pooled["split"]) == {"test"} and (pooled["repeats"] == 1).all()


def test_pooled_table_resolves_what_the_splits_cannot_and_says_so_on_the_page():
    tables, boots = repeats_of([BASE + np.roll(STEPS, r) for r in range(5)])
    pooled = pooled_table(tables, boots)
    row = pooled[(pooled["entry"] == "m") & (pooled["reference"] == "se_ard")].iloc[0]
    assert row["rmse_verdict"] == "better" and row["rmse_splits"] == "0 better, 0 worse, 5 level"
    assert row["repeats"] == 5
    # the best peer is the same model in every split: se_ard (2.0) ahead of hgb (2.5)
    assert pooled_best_peer(tables, "scm") == "se_ard"
    page = pooled_markdown(pooled, {"scm": "SCM-like"})
    assert "**SCM-like**, pooled over 5 split(s), test runs" in page
    assert "better" in page and "0 better, 0 worse, 5 level" in page
    assert "RMSE better for m" in page
    assert "| hgb |" not in page  # the peers' own comparisons are in the table files only


def test_validation_predictions_are_pooled_apart_from_the_test_rows():
    test_gp, test_peers = repeat_predictions(0, BASE + STEPS)
    val_gp, val_peers = repeat_predictions(0, BASE - 0.5, "validation")
    gp_all = pd.concat([test_gp.assign(split="test"), val_gp.assign(split="validation")])
    peers_all = pd.concat([test_peers.assign(split="test"), val_peers.assign(split="validation")])
    # a table without a split column is all test rows
    assert len(predictions_of_split(test_gp, "test")) == len(test_gp)
    assert predictions_of_split(test_gp, "validation").empty
    test_rows = predictions_of_split(gp_all, "test")
    assert "split" not in test_rows and set(test_rows["run_id"]) == set(test_gp["run_id"])
    tables, _ = repeats_of([BASE + STEPS])
    boots = {
        0: split_bootstraps(
            predictions_of_split(gp_all, "validation").drop(columns="repeat"),
            predictions_of_split(peers_all, "validation").drop(columns="repeat"),
        )
    }
    pooled = pooled_table(tables, boots, "validation", peers={"scm": "se_ard"})
    row = pooled[(pooled["entry"] == "m") & (pooled["reference"] == "se_ard")].iloc[0]
    assert row["split"] == "validation"
    assert row["rmse"] == pytest.approx(-0.5) and row["rmse_verdict"] == "better"


def test_a_split_with_one_test_run_is_counted_without_an_interval():
    tables, boots = repeats_of([BASE + STEPS, np.array([1.0])])
    row = pooled_table(tables, boots).query("entry == 'm' and reference == 'se_ard'").iloc[0]
    assert row["rmse_verdict"] == "n/a"  # no pooled interval: one stratum has no spread
    assert row["rmse_splits"] == "0 better, 0 worse, 1 level, 1 n/a"


def test_a_table_dataset_s_pooled_page_speaks_of_its_groups():
    tables, boots = repeats_of([BASE + np.roll(STEPS, r) for r in range(2)])
    page = pooled_markdown(pooled_table(tables, boots), {"scm": "mine"}, units={"scm": "group"})
    assert "pooled over 2 split(s), test groups" in page and "test runs" not in page
    assert "Pooled verdict (test groups)" in page
