"""The SLURM profile's numbers come from measured benchmarks, by a command, not by hand."""

import pandas as pd
from conftest import REPO

from wheelgp.cluster import main, rule_resources

PROFILE = REPO / "workflow" / "profiles" / "slurm"


def bench(rows):
    return pd.DataFrame(
        rows, columns=["rule", "wildcards", "repeat", "wall_seconds", "cpu_seconds", "max_rss_mib"]
    )


def test_threads_memory_and_runtime_follow_the_busiest_job_of_a_rule():
    rows = [
        ("search", "scm/greedy_bic", 0, 100.0, 190.0, 800.0),
        ("search", "terra/halving", 0, 400.0, 400.0, 1200.0),
        ("ingest", "scm", 0, 3.0, 2.9, 300.0),
    ]
    table = rule_resources(bench(rows)).set_index("rule")
    assert table.loc["search", "threads"] == 2  # 1.9 CPU-seconds per second
    assert table.loc["search", "mem_mb"] == 2048  # 1200 MiB x 1.5 = 1887 MB, up to 256s
    assert table.loc["search", "runtime"] == 20  # 400 s x 3, in minutes
    assert table.loc["ingest"].tolist() == [1, 1024, 5]  # the floors


def test_simulate_is_one_rule_per_dataset():
    rows = [("simulate", "terra", 0, 30.0, 58.0, 500.0), ("simulate", "scm", 0, 90.0, 170.0, 900.0)]
    table = rule_resources(bench(rows))
    assert table["rule"].tolist() == ["simulate_scm", "simulate_terra"]


def test_the_shipped_profile_is_what_the_command_makes_of_the_shipped_benchmarks(
    capsys, monkeypatch
):
    monkeypatch.chdir(REPO)
    assert main(["workflow/profiles/slurm/benchmarks"]) == 0
    assert capsys.readouterr().out == (PROFILE / "config.yaml").read_text()
