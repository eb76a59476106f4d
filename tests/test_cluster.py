"""The SLURM profile's numbers come from measured benchmarks, by a command, not by hand."""

import pandas as pd
import pytest
import yaml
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


@pytest.mark.parametrize("profile", ["slurm", "slurm-thesis"])
def test_the_shipped_profile_is_what_the_command_makes_of_the_shipped_benchmarks(
    profile, capsys, monkeypatch
):
    monkeypatch.chdir(REPO)
    assert main([f"workflow/profiles/{profile}/benchmarks"]) == 0
    assert capsys.readouterr().out == (PROFILE.parent / profile / "config.yaml").read_text()


def test_the_thesis_profile_gives_the_evaluation_what_the_thesis_scale_needs():
    default, thesis = (
        yaml.safe_load((PROFILE.parent / p / "config.yaml").read_text())["set-resources"]
        for p in ("slurm", "slurm-thesis")
    )
    assert thesis["evaluate"]["mem_mb"] > 2 * default["evaluate"]["mem_mb"]
    assert thesis["evaluate"]["runtime"] > default["evaluate"]["runtime"]
