"""Tables 3.3-3.8 (per method), the overall comparison with intervals, per run, calibration, and
its summary over repeats."""

import numpy as np
import pandas as pd
import pytest

from wheelgp.evaluate.runs import run_regimes
from wheelgp.tables import (
    method_table,
    method_timings,
    overall_table,
    repeats_summary,
    write_table_files,
)
from wheelgp.tables.evaluation import (
    calibration_table,
    dataset_verdict,
    entry_transforms,
    input_set_label,
    overall_markdown,
    per_run_table,
    repeats_verdicts,
)


def gp_rows(dataset, method, basic, final, found=None):
    """Results of evaluate_method with the metrics of each model given as (rmse, nlpd, cov)."""
    rows = []
    for model, (rmse, nlpd, cov) in (("basic", basic), ("found", found or final), ("final", final)):
        rows.append(
            dict(
                dataset=dataset,
                method=method,
                model=model,
                status="ok",
                n_train=800,
                n_test=100,
                rmse=rmse,
                mae=rmse / 2,
                r2=0.9,
                nlpd=nlpd,
                coverage95=cov,
            )
        )
    return rows


def peer_rows(dataset, hgb, linear):
    return [
        dict(
            dataset=dataset,
            model=m,
            status="ok",
            n_train=14000,
            n_test=100,
            rmse=r,
            mae=r / 2,
            r2=0.8,
            nlpd=n,
            coverage95=c,
        )
        for m, (r, n, c) in (("hgb", hgb), ("linear", linear))
    ]


def test_method_table_has_the_thesis_rows_and_columns():
    results = pd.DataFrame(gp_rows("scm", "greedy_bic", (2.0, 1.5, 0.9), (1.0, 1.0, 0.95)))
    timings = pd.DataFrame(
        {"model": ["final", "basic", "found"], "train_seconds": [30.0, 1.0, 2.0]}
    )
    table = method_table(results)
    assert list(table.columns) == ["Model", "RMSE", "MAE"]
    assert list(table["Model"]) == ["Basic model", "Found model", "Final model"]
    assert list(table["RMSE"]) == [2.0, 1.0, 1.0]
    structures = {"basic": "Constant × RBF + White", "found": "A", "final": "B"}
    named = method_table(results, structures)
    assert list(named.columns) == ["Model", "Kernel", "RMSE", "MAE"]
    assert list(named["Kernel"]) == ["Constant × RBF + White", "A", "B"]
    times = method_timings(timings)
    assert list(times.columns) == ["Model", "Training time [s]"]
    assert list(times["Training time [s]"]) == [1.0, 2.0, 30.0]


def test_method_table_names_a_missing_model():
    results = pd.DataFrame(gp_rows("scm", "m", (2.0, 1.5, 0.9), (1.0, 1.0, 0.95)))
    results = results[results["model"] != "found"]
    timings = pd.DataFrame({"model": ["basic", "final"], "train_seconds": [1.0, 3.0]})
    with pytest.raises(ValueError, match="found"):
        method_table(results)
    with pytest.raises(ValueError, match=r"timings have no row for model\(s\) \['found'\]"):
        method_timings(timings)


N_RUNS, ROWS = 10, 6
_rng = np.random.default_rng(0)
Y = _rng.normal(size=N_RUNS * ROWS)
#: one shared standard-normal error per row: the models' errors are its multiples (paired)
ERROR = _rng.normal(size=N_RUNS * ROWS)
RUN_ID = np.repeat([f"run_{i:02d}" for i in range(N_RUNS)], ROWS)


def prediction(model, scale, std=None, **labels):
    """Error ``scale * ERROR`` (``scale`` a number or one per run), calibrated std by default."""
    scale = np.repeat(scale, ROWS) if np.ndim(scale) else np.full(len(Y), scale)
    std = scale if std is None else np.full(len(Y), std)
    frame = pd.DataFrame(
        dict(model=model, run_id=RUN_ID, step=np.tile(np.arange(ROWS), N_RUNS), y=Y)
    )
    frame["mean"], frame["std"] = Y + scale * ERROR, std
    return frame.assign(**labels)


FINALS = {
    "good": (1.0, None),
    "overconfident": (1.0, 0.2),
    "worse_than_trees": (1.6, None),
    # better than basic on one run only: a lower point RMSE the bootstrap cannot confirm
    "one_lucky_run": ([0.3] + [2.0] * (N_RUNS - 1), None),
}
PEERS = {"hgb": 1.5, "linear": 3.0, "se_ard": 1.8}


@pytest.fixture(scope="module")
def overall():
    gp, gp_pred = [], []
    for method, (scale, std) in FINALS.items():
        gp += gp_rows("scm", method, (2.0, 2.0, 0.95), (1.0, 1.0, 0.95))
        labels = dict(dataset="scm", method=method)
        gp_pred += [prediction(m, 2.0, **labels) for m in ("basic", "found")]
        gp_pred.append(prediction("final", scale, std, **labels))
    peers = pd.DataFrame(peer_rows("scm", (1.5, 1.8, 0.94), (3.0, 2.5, 0.95)))
    peers = pd.concat([peers, peers.iloc[:1].assign(model="se_ard", n_train=800)])
    peer_pred = [prediction(m, s, dataset="scm") for m, s in PEERS.items()]
    table, boots = overall_table(
        pd.DataFrame(gp), peers, pd.concat(gp_pred), pd.concat(peer_pred), {"resamples": 1000}
    )
    return table.set_index("entry"), boots


def test_overall_table_has_basic_once_then_finals_then_peers(overall):
    table, _ = overall
    assert list(table.index) == ["basic", *sorted(FINALS), "hgb", "linear", "se_ard"]
    assert list(table["kind"]) == ["basic"] + ["final"] * len(FINALS) + ["peer"] * 3


def test_every_metric_has_an_interval_around_its_value(overall):
    table, _ = overall
    for metric in ("rmse", "mae", "r2", "nlpd", "coverage95"):
        assert (table[f"{metric}_low"] <= table[metric]).all()
        assert (table[metric] <= table[f"{metric}_high"]).all()
        assert (table[f"{metric}_low"] < table[f"{metric}_high"]).all()
    assert table.loc["good", "rmse"] == pytest.approx(np.sqrt(np.mean(ERROR**2)))


def test_best_peer_is_the_peer_with_the_lowest_test_rmse(overall):
    table, _ = overall
    assert set(table["best_peer"]) == {"hgb"}


def test_differences_are_paired_and_a_model_against_itself_is_zero(overall):
    table, _ = overall
    good = table.loc["good"]
    assert good["rmse_vs_basic"] == pytest.approx(good["rmse"] - table.loc["basic", "rmse"])
    # errors proportional on every row: the paired difference has no spread in sign
    assert good["rmse_vs_basic_high"] < 0
    for column in ("rmse_vs_best_peer", "rmse_vs_best_peer_low", "nlpd_vs_best_peer_high"):
        assert table.loc["hgb", column] == 0.0
    assert not table.loc["hgb", "beats_best_peer"] and not table.loc["basic", "beats_basic"]


def test_a_lower_point_rmse_carried_by_one_run_does_not_beat_the_basic_model(overall):
    lucky = overall[0].loc["one_lucky_run"]
    assert lucky["rmse_vs_basic"] < 0
    assert lucky["rmse_vs_basic_high"] >= 0 and not lucky["beats_basic"]


def test_meets_goal_needs_every_reference_beaten_and_a_calibrated_coverage(overall):
    table, _ = overall
    goal = table["meets_goal"]
    assert goal["good"]
    assert table.loc["overconfident", "coverage95_high"] < 0.92 and not goal["overconfident"]
    assert not table.loc["worse_than_trees", "beats_best_peer"] and not goal["worse_than_trees"]
    assert table.loc["worse_than_trees", "beats_basic"]
    assert not goal["one_lucky_run"] and not goal["basic"] and not goal["hgb"]


def test_verdict_names_the_models_that_meet_the_goal(overall):
    table, _ = overall
    assert dataset_verdict(table.reset_index()).startswith("good meet(s) the goal")
    without_good = table.drop(index="good").reset_index()
    verdict = dataset_verdict(without_good)
    assert verdict.startswith("No final model meets the goal (10 test runs)")
    in_groups = dataset_verdict(without_good, "group")
    assert in_groups.startswith("No final model meets the goal (10 test groups)")
    assert "overconfident" in verdict and "misses [0.92, 0.98]" in verdict
    # lower RMSE than basic on every run, but over-confident: NLPD is higher
    assert "does not beat basic: RMSE -1.01 [" in verdict and "] lower, NLPD " in verdict
    assert "] higher" in verdict


def test_per_run_table_lists_each_run_worst_first(overall):
    table, boots = overall
    regimes = pd.DataFrame({"run_id": [f"run_{i:02d}" for i in range(N_RUNS)], "rows": ROWS})
    runs = per_run_table(table.reset_index(), boots["scm"], regimes)
    assert len(runs) == N_RUNS
    assert [c for c in runs.columns if c.startswith("rmse_")] == [
        "rmse_good",
        "rmse_basic",
        "rmse_hgb",
    ]
    assert runs["rmse_good"].is_monotonic_decreasing
    run = runs.iloc[0]
    mask = RUN_ID == run["run_id"]
    assert run["rmse_basic"] == pytest.approx(2.0 * np.sqrt(np.mean(ERROR[mask] ** 2)))


def test_calibration_table_has_every_nominal_level_for_every_entry(overall):
    table, boots = overall
    kinds = table["kind"].to_dict()
    calibration = calibration_table("scm", boots["scm"], kinds)
    assert len(calibration) == len(kinds) * 5
    assert sorted(set(calibration["nominal"])) == [0.5, 0.8, 0.9, 0.95, 0.99]
    over = calibration[calibration["entry"] == "overconfident"]
    assert (over["coverage"] < over["nominal"]).all()


def test_overall_page_prints_values_with_intervals_and_a_verdict(overall):
    text = overall_markdown(overall[0].reset_index(), {"scm": "SCM-like"})
    assert "## SCM-like" in text and "**Verdict:** good meet(s) the goal" in text
    good = overall[0].loc["good"]
    assert f"| good | final | 800 | {good['rmse']:.3g} [{good['rmse_low']:.3g}, " in text


def test_table_files_hold_the_same_rows(tmp_path, overall):
    table = overall[0].reset_index()
    write_table_files(
        table, tmp_path / "t.parquet", tmp_path / "t.csv", tmp_path / "t.md", title="Overall"
    )
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "t.parquet"), table)
    assert len(pd.read_csv(tmp_path / "t.csv")) == len(table)
    markdown = (tmp_path / "t.md").read_text()
    assert markdown.startswith("# Overall\n")
    assert markdown.count("\n| ") == len(table) + 2  # header, rule, one line per row


def test_run_regimes_give_each_runs_spread_of_target_and_angular_velocity():
    frame = pd.DataFrame(
        {
            "run_id": ["b", "b", "a", "a"],
            "force_x": [1.0, 3.0, 5.0, 5.0],
            "angular_velocity_y": [0.0, 2.0, 1.0, 1.0],
            "velocity_x": [9.0, 0.0, 1.0, 2.0],
        }
    )
    regimes = run_regimes(frame, "force_x", ["velocity_x", "angular_velocity_y"])
    assert list(regimes.columns) == [
        "run_id",
        "rows",
        "force_x_mean",
        "force_x_std",
        "angular_velocity_y_std",
    ]
    assert list(regimes["run_id"]) == ["a", "b"]
    assert list(regimes["force_x_std"]) == [0.0, 1.0]
    assert list(regimes["angular_velocity_y_std"]) == [0.0, 1.0]


def repeat_table(final_rmse, trees_rmse, entries=("basic", "good", "hgb", "linear")):
    """A per-repeat overall table: RMSE per entry, MAE half of it; "good" meets the goal
    where it beats the trees."""
    rmse = {"basic": 2.0, "good": final_rmse, "hgb": trees_rmse, "linear": 3.0}
    kind = {"basic": "basic", "good": "final", "a": "final", "hgb": "peer", "linear": "peer"}
    rmse["a"] = final_rmse
    rows = [
        dict(
            dataset="scm",
            entry=e,
            kind=kind[e],
            rmse=rmse[e],
            mae=rmse[e] / 2,
            r2=0.9,
            nlpd=1.0,
            coverage95=0.95,
            meets_goal=kind[e] == "final" and rmse[e] < trees_rmse,
        )
        for e in entries
    ]
    return pd.DataFrame(rows)


def test_repeats_summary_gives_mean_and_sample_std_over_repeats_per_entry():
    summary = repeats_summary(
        {0: repeat_table(1.0, 1.5), 1: repeat_table(1.4, 1.2), 2: repeat_table(1.6, 1.8)}
    )
    assert list(summary["entry"]) == ["basic", "good", "hgb", "linear"]
    good = summary.set_index("entry").loc["good"]
    assert good["repeats"] == 3
    assert good["rmse_mean"] == pytest.approx(4.0 / 3)
    assert good["rmse_std"] == pytest.approx(pd.Series([1.0, 1.4, 1.6]).std(ddof=1))
    assert good["mae_mean"] == pytest.approx(4.0 / 6)
    assert good["meets_goal_repeats"] == 2  # in repeat 1 the trees (1.2) beat it (1.4)
    assert summary.set_index("entry").loc["basic", "rmse_std"] == 0.0


def test_repeats_summary_counts_the_repeats_a_comparison_held_in():
    tables = {
        r: repeat_table(1.0, 1.5).assign(beats_basic=[False, r > 0, False, False]) for r in range(3)
    }
    summary = repeats_summary(tables).set_index("entry")
    assert summary.loc["good", "beats_basic_repeats"] == 2
    assert summary.loc["basic", "beats_basic_repeats"] == 0


def test_the_fitted_white_noise_goes_from_the_results_to_the_tables_and_over_the_repeats():
    gp = pd.DataFrame(gp_rows("scm", "good", (2.0, 2.0, 0.95), (1.0, 1.0, 0.95)))
    gp["white_noise"] = [0.1, 0.05, 1e-5]  # basic, found, final
    peers = pd.DataFrame(peer_rows("scm", (1.5, 1.8, 0.94), (3.0, 2.5, 0.95)))
    preds = [prediction(m, 1.0, dataset="scm", method="good") for m in ("basic", "final")]
    table, _ = overall_table(
        gp, peers, pd.concat(preds), pd.concat([prediction("hgb", 1.5, dataset="scm")]),
        {"resamples": 50},
    )  # fmt: skip
    noise = table.set_index("entry")["white_noise"]
    assert noise["basic"] == 0.1 and noise["good"] == 1e-5 and np.isnan(noise["hgb"])
    summary = repeats_summary({0: table, 1: table.assign(white_noise=table["white_noise"] * 3)})
    final = summary.set_index("entry").loc["good"]
    assert final["white_noise_mean"] == pytest.approx(2e-5)
    assert "white_noise_mean" not in repeats_summary({0: table.drop(columns="white_noise")})


def test_each_repeat_gets_its_own_verdict_per_dataset(overall):
    table = overall[0].reset_index()
    verdicts = repeats_verdicts({0: table, 1: table[table["entry"] != "good"]})
    assert list(verdicts["repeat"]) == [0, 1]
    assert verdicts["verdict"].iloc[0].startswith("good meet(s) the goal")
    assert verdicts["verdict"].iloc[1].startswith("No final model meets the goal")


def test_repeats_summary_counts_the_repeats_an_entry_appears_in():
    one = repeat_table(1.0, 1.5, entries=("basic", "a", "hgb", "linear"))
    other = one[one["entry"] != "a"]
    summary = repeats_summary({0: one, 1: other}).set_index("entry")
    assert summary.loc["a", "repeats"] == 1 and summary.loc["hgb", "repeats"] == 2
    assert pd.isna(summary.loc["a", "rmse_std"])


def test_markdown_footer_follows_the_table(tmp_path):
    write_table_files(
        repeat_table(1.0, 1.5),
        tmp_path / "t.parquet",
        tmp_path / "t.csv",
        tmp_path / "t.md",
        footer="See [r0](x).",
    )
    assert (tmp_path / "t.md").read_text().endswith("|\n\nSee [r0](x).\n")


def test_input_set_label_lists_the_derived_columns_the_features_hold():
    derived = ["slip", "slip_relaxed", "slip_mean30", "sinkage"]
    features = ["velocity_x", "slip_mean30", "gravity_x", "slip"]
    assert input_set_label(features, derived) == "thesis inputs + derived: slip_mean30, slip"
    assert input_set_label(["velocity_x", "gravity_x"], derived) == "thesis inputs"
    assert input_set_label(["velocity_x"], []) == "thesis inputs"
    assert input_set_label(["a", "b"], [], table=True) == "the table's columns"


def test_entry_transforms_read_the_fitted_models_and_the_peers():
    fitted = {
        "halving": {
            "models": {
                "basic": {"config": {"input_scaling": "standard"}},
                "final": {"config": {"input_scaling": "standard"}},
            },
            "search_input_transform": "rank_gauss",
        },
        "compositional": {
            "models": {
                "basic": {"config": {"input_scaling": "standard"}},
                "final": {"config": {"input_scaling": "rank_gauss"}},
            }
        },
    }
    out = entry_transforms(fitted, {"models": {"hgb": {}, "se_ard": {}}})
    assert out["halving"] == {"input_transform": "standard", "search_transform": "rank_gauss"}
    # a fitted.json from before the search had transforms: its search standardised
    assert out["compositional"] == {"input_transform": "rank_gauss", "search_transform": "standard"}
    assert out["basic"]["input_transform"] == "standard"
    assert (
        out["hgb"]["input_transform"] == "none" and out["se_ard"]["input_transform"] == "standard"
    )


def test_overall_table_and_page_say_which_inputs_and_transform_a_result_used():
    gp = pd.DataFrame(gp_rows("scm", "good", (2.0, 2.0, 0.95), (1.0, 1.0, 0.95)))
    labels = dict(dataset="scm", method="good")
    gp_pred = pd.concat(
        [prediction(m, 2.0 if m != "final" else 1.0, **labels) for m in ("basic", "found", "final")]
    )
    peers = pd.DataFrame(peer_rows("scm", (1.5, 1.8, 0.94), (3.0, 2.5, 0.95)))
    peer_pred = pd.concat([prediction(m, PEERS[m], dataset="scm") for m in ("hgb", "linear")])
    inputs = {"scm": "thesis inputs + derived: slip"}
    transforms = {
        "scm": {
            "basic": {"input_transform": "standard", "search_transform": ""},
            "good": {"input_transform": "rank_gauss", "search_transform": "standard"},
            "hgb": {"input_transform": "none", "search_transform": ""},
        }
    }
    table, _ = overall_table(gp, peers, gp_pred, peer_pred, {"resamples": 200}, inputs, transforms)
    table = table.set_index("entry")
    assert set(table["inputs"]) == {"thesis inputs + derived: slip"}
    assert table.loc["good", "input_transform"] == "rank_gauss"
    assert table.loc["good", "search_transform"] == "standard"
    assert table.loc["hgb", "input_transform"] == "none"
    assert table.loc["linear", "input_transform"] == ""  # not given: left empty, not guessed
    text = overall_markdown(table.reset_index(), {"scm": "SCM-like"})
    assert "**Inputs:** thesis inputs + derived: slip." in text
    assert "| good | final | 800 | rank_gauss (search: standard) |" in text
    assert "| basic | basic | 800 | standard |" in text


def test_a_table_dataset_s_verdicts_count_its_groups(overall):
    table = overall[0].reset_index()
    one = table.assign(dataset="tab")
    # one test group: no interval, said in the dataset's own unit
    n = int(one["n_test_runs"].iloc[0])
    verdicts = repeats_verdicts({0: one}, {"tab": "group"})
    assert f"{n} test groups" in verdicts["verdict"].iloc[0]
    assert "run" not in verdicts["verdict"].iloc[0]
    assert f"{n} test runs" in repeats_verdicts({0: one})["verdict"].iloc[0]
