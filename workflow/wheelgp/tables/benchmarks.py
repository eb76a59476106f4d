"""Where the time goes: Snakemake ``benchmark:`` files aggregated per rule."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

#: Columns Snakemake 9 writes into a benchmark TSV (memory in MiB, times in s).
BENCHMARK_COLUMNS = (
    "s",
    "h:m:s",
    "max_rss",
    "max_vms",
    "max_uss",
    "max_pss",
    "io_in",
    "io_out",
    "mean_load",
    "cpu_time",
)


def benchmark_job(path: str | os.PathLike, root: str = "benchmarks") -> tuple[str, str]:
    """``(rule, wildcards)`` of ``<root>/<rule>/<wildcards...>.tsv``.

    ``benchmarks/evaluate/scm/greedy_bic.tsv`` -> ``("evaluate", "scm/greedy_bic")``.
    Without a ``root`` folder in the path the parent folder is the rule.
    """
    parts = Path(path).with_suffix("").parts
    if root in parts[:-1]:
        at = len(parts) - 1 - parts[::-1].index(root)
        rule, rest = parts[at + 1], parts[at + 2 :]
        if not rest:  # benchmarks/<rule>.tsv: a rule without wildcards
            return rule, ""
        return rule, "/".join(rest)
    if len(parts) < 2:
        return parts[-1], ""
    return parts[-2], parts[-1]


def read_benchmarks(paths: Sequence[str | os.PathLike], root: str = "benchmarks") -> pd.DataFrame:
    """One row per benchmark repeat: ``rule, wildcards, repeat, wall_seconds, ...``.

    Snakemake writes ``NA`` where it could not measure (a job too short for the
    memory sampler); those become NaN.
    """
    frames = []
    for path in paths:
        raw = pd.read_csv(path, sep="\t", na_values=["NA", "-"])
        missing = [c for c in ("s", "max_rss", "cpu_time") if c not in raw.columns]
        if missing:
            raise ValueError(f"benchmark table: {path} has no column(s) {missing}")
        rule, wildcards = benchmark_job(path, root)
        frames.append(
            pd.DataFrame(
                {
                    "rule": rule,
                    "wildcards": wildcards,
                    "repeat": range(len(raw)),
                    "wall_seconds": pd.to_numeric(raw["s"], errors="coerce"),
                    "cpu_seconds": pd.to_numeric(raw["cpu_time"], errors="coerce"),
                    "max_rss_mib": pd.to_numeric(raw["max_rss"], errors="coerce"),
                }
            )
        )
    if not frames:
        return pd.DataFrame(
            columns=["rule", "wildcards", "repeat", "wall_seconds", "cpu_seconds", "max_rss_mib"]
        )
    return pd.concat(frames, ignore_index=True).sort_values(
        ["rule", "wildcards", "repeat"], ignore_index=True
    )


def benchmark_jobs(paths: Sequence[str | os.PathLike], root: str = "benchmarks") -> pd.DataFrame:
    """Per job: wall and CPU seconds (repeats averaged) and peak resident memory.

    Columns ``rule, wildcards, wall_seconds, cpu_seconds, max_rss_mib``, the
    largest peak memory first (ties by rule and wildcards): the list a user
    sizes cluster jobs from.
    """
    runs = read_benchmarks(paths, root)
    jobs = runs.groupby(["rule", "wildcards"], as_index=False).agg(
        wall_seconds=("wall_seconds", "mean"),
        cpu_seconds=("cpu_seconds", "mean"),
        max_rss_mib=("max_rss_mib", "max"),
    )
    return jobs.sort_values(
        ["max_rss_mib", "rule", "wildcards"],
        ascending=[False, True, True],
        na_position="last",
        ignore_index=True,
    )


def benchmark_table(paths: Sequence[str | os.PathLike], root: str = "benchmarks") -> pd.DataFrame:
    """Per rule: jobs, summed and largest wall time, summed CPU time, peak memory.

    Returns
    -------
    DataFrame sorted by total wall time (largest first), columns ``rule, jobs,
    wall_seconds_sum, wall_seconds_max, slowest_job, cpu_seconds_sum,
    max_rss_mib_peak, wall_share`` (the rule's share of all benchmarked wall
    time). Repeats of one job are averaged first.
    """
    columns = [
        "rule",
        "jobs",
        "wall_seconds_sum",
        "wall_seconds_max",
        "slowest_job",
        "cpu_seconds_sum",
        "max_rss_mib_peak",
        "wall_share",
    ]
    jobs = benchmark_jobs(paths, root)
    if jobs.empty:
        return pd.DataFrame(columns=columns)
    rows = []
    for rule, group in jobs.groupby("rule", sort=True):
        slowest = (
            group.loc[group["wall_seconds"].idxmax()]
            if group["wall_seconds"].notna().any()
            else None
        )
        rows.append(
            {
                "rule": rule,
                "jobs": len(group),
                "wall_seconds_sum": group["wall_seconds"].sum(),
                "wall_seconds_max": group["wall_seconds"].max(),
                "slowest_job": "" if slowest is None else slowest["wildcards"],
                "cpu_seconds_sum": group["cpu_seconds"].sum(),
                "max_rss_mib_peak": group["max_rss_mib"].max(),
            }
        )
    table = pd.DataFrame(rows, columns=columns[:-1])
    total = table["wall_seconds_sum"].sum()
    table["wall_share"] = table["wall_seconds_sum"] / total if total > 0 else float("nan")
    return table.sort_values(
        ["wall_seconds_sum", "rule"], ascending=[False, True], ignore_index=True
    )
