"""Benchmark aggregation: Snakemake benchmark TSVs into per-rule time and memory."""

import pandas as pd
import pytest

from wheelgp.tables import benchmark_table
from wheelgp.tables.benchmarks import BENCHMARK_COLUMNS, benchmark_job, benchmark_jobs


def write_benchmark(path, rows):
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = ["\t".join(BENCHMARK_COLUMNS)]
    for seconds, rss in rows:
        lines.append(f"{seconds}\t0:00:01\t{rss}\t100\t90\t95\t0.1\t0.2\t50.0\t{seconds / 2}")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_rule_and_wildcards_come_from_the_path():
    assert benchmark_job("benchmarks/evaluate/scm/greedy_bic.tsv") == ("evaluate", "scm/greedy_bic")
    assert benchmark_job("/abs/benchmarks/pca/terra.tsv") == ("pca", "terra")
    assert benchmark_job("benchmarks/tables.tsv") == ("tables", "")


@pytest.fixture
def table(tmp_path):
    root = tmp_path / "benchmarks"
    paths = [
        write_benchmark(root / "evaluate" / "scm" / "greedy.tsv", [(10.0, 500.0)]),
        write_benchmark(root / "evaluate" / "terra" / "greedy.tsv", [(4.0, 900.0)]),
        write_benchmark(root / "pca" / "scm.tsv", [(1.0, 200.0), (3.0, 250.0)]),  # 2 repeats
    ]
    return benchmark_table(paths)


def test_rules_are_sorted_by_total_wall_time(table):
    assert list(table["rule"]) == ["evaluate", "pca"]


def test_wall_time_is_summed_and_maximised_per_rule(table):
    evaluate = table.set_index("rule").loc["evaluate"]
    assert evaluate["jobs"] == 2
    assert evaluate["wall_seconds_sum"] == pytest.approx(14.0)
    assert evaluate["wall_seconds_max"] == pytest.approx(10.0)
    assert evaluate["slowest_job"] == "scm/greedy"
    assert evaluate["cpu_seconds_sum"] == pytest.approx(7.0)


def test_peak_memory_is_the_largest_rss_of_the_rule(table):
    assert table.set_index("rule").loc["evaluate", "max_rss_mib_peak"] == pytest.approx(900.0)


def test_repeats_of_one_job_are_averaged(table):
    pca = table.set_index("rule").loc["pca"]
    assert pca["jobs"] == 1
    assert pca["wall_seconds_sum"] == pytest.approx(2.0)
    assert table["wall_share"].sum() == pytest.approx(1.0)


def test_every_job_is_listed_with_its_peak_memory_largest_first(tmp_path):
    root = tmp_path / "benchmarks"
    paths = [
        write_benchmark(root / "evaluate" / "scm" / "greedy.tsv", [(10.0, 500.0)]),
        write_benchmark(root / "evaluate" / "terra" / "greedy.tsv", [(4.0, 900.0)]),
        write_benchmark(root / "pca" / "scm.tsv", [(1.0, 200.0), (3.0, 250.0)]),
    ]
    jobs = benchmark_jobs(paths)
    assert list(zip(jobs["rule"], jobs["wildcards"], strict=True)) == [
        ("evaluate", "terra/greedy"),
        ("evaluate", "scm/greedy"),
        ("pca", "scm"),
    ]
    assert list(jobs["max_rss_mib"]) == pytest.approx([900.0, 500.0, 250.0])
    assert jobs.set_index("wildcards").loc["scm", "wall_seconds"] == pytest.approx(2.0)


def test_na_memory_is_read_as_missing(tmp_path):
    path = write_benchmark(tmp_path / "benchmarks" / "split" / "scm.tsv", [(0.5, "NA")])
    table = benchmark_table([path])
    assert pd.isna(table.loc[0, "max_rss_mib_peak"])
    assert table.loc[0, "wall_seconds_sum"] == pytest.approx(0.5)
