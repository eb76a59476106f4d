"""Tables 3.3-3.8 (per method), the overall comparison with the peers, its summary over repeats."""

import pandas as pd
import pytest

from wheelgp.tables import (
    method_table,
    method_timings,
    overall_table,
    repeats_summary,
    write_table_files,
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


@pytest.fixture
def overall():
    gp = pd.DataFrame(
        gp_rows("scm", "good", (2.0, 2.0, 0.95), (1.0, 1.0, 0.95))
        + gp_rows("scm", "overconfident", (2.0, 2.0, 0.95), (1.0, 1.0, 0.80))
        + gp_rows("scm", "worse_than_trees", (2.0, 2.0, 0.95), (1.6, 1.2, 0.95))
    )
    peers = pd.DataFrame(peer_rows("scm", (1.5, 1.8, 0.94), (3.0, 2.5, 0.95)))
    return overall_table(gp, peers)


def test_overall_table_has_basic_once_then_finals_then_peers(overall):
    assert list(overall["entry"]) == [
        "basic",
        "good",
        "overconfident",
        "worse_than_trees",
        "hgb",
        "linear",
    ]
    assert list(overall["kind"]) == ["basic", "final", "final", "final", "peer", "peer"]


def test_overall_table_deltas_are_differences_to_basic_and_hgb(overall):
    good = overall.set_index("entry").loc["good"]
    assert good["rmse_vs_basic"] == pytest.approx(1.0 - 2.0)
    assert good["nlpd_vs_hgb"] == pytest.approx(1.0 - 1.8)
    assert overall.set_index("entry").loc["hgb", "rmse_vs_hgb"] == 0.0


def test_meets_goal_needs_both_references_beaten_and_calibrated_coverage(overall):
    goal = overall.set_index("entry")["meets_goal"]
    assert goal["good"]
    assert not goal["overconfident"]  # coverage 0.80 outside [0.92, 0.98]
    assert not goal["worse_than_trees"]  # RMSE 1.6 > hgb 1.5
    assert not goal["basic"] and not goal["hgb"]


def test_table_files_hold_the_same_rows(tmp_path, overall):
    write_table_files(
        overall, tmp_path / "t.parquet", tmp_path / "t.csv", tmp_path / "t.md", title="Overall"
    )
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "t.parquet"), overall)
    assert len(pd.read_csv(tmp_path / "t.csv")) == len(overall)
    markdown = (tmp_path / "t.md").read_text()
    assert markdown.startswith("# Overall\n")
    assert markdown.count("\n| ") == len(overall) + 2  # header, rule, one line per row


def test_repeats_summary_gives_mean_and_sample_std_over_repeats_per_entry():
    def repeat(final_rmse, trees_rmse):
        gp = pd.DataFrame(gp_rows("scm", "good", (2.0, 2.0, 0.95), (final_rmse, 1.0, 0.95)))
        return overall_table(gp, pd.DataFrame(peer_rows("scm", (trees_rmse, 1.8, 0.94), (3, 3, 1))))

    summary = repeats_summary({0: repeat(1.0, 1.5), 1: repeat(1.4, 1.2), 2: repeat(1.6, 1.8)})
    assert list(summary["entry"]) == ["basic", "good", "hgb", "linear"]
    good = summary.set_index("entry").loc["good"]
    assert good["repeats"] == 3
    assert good["rmse_mean"] == pytest.approx(4.0 / 3)
    assert good["rmse_std"] == pytest.approx(pd.Series([1.0, 1.4, 1.6]).std(ddof=1))
    assert good["mae_mean"] == pytest.approx(4.0 / 6)
    assert good["meets_goal_repeats"] == 2  # in repeat 1 the trees (1.2) beat it (1.4)
    assert summary.set_index("entry").loc["basic", "rmse_std"] == 0.0


def test_repeats_summary_counts_the_repeats_an_entry_appears_in():
    one = overall_table(
        pd.DataFrame(gp_rows("scm", "a", (2.0, 2.0, 0.95), (1.0, 1.0, 0.95))),
        pd.DataFrame(peer_rows("scm", (1.5, 1.8, 0.94), (3, 3, 1))),
    )
    other = one[one["entry"] != "a"]
    summary = repeats_summary({0: one, 1: other}).set_index("entry")
    assert summary.loc["a", "repeats"] == 1 and summary.loc["hgb", "repeats"] == 2
    assert pd.isna(summary.loc["a", "rmse_std"])


def test_markdown_footer_follows_the_table(tmp_path, overall):
    write_table_files(
        overall,
        tmp_path / "t.parquet",
        tmp_path / "t.csv",
        tmp_path / "t.md",
        footer="See [r0](x).",
    )
    assert (tmp_path / "t.md").read_text().endswith("|\n\nSee [r0](x).\n")
