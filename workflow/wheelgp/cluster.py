"""Cluster resources from measured benchmarks: the numbers of the SLURM workflow profile.

``python -m wheelgp.cluster benchmarks > workflow/profiles/slurm/config.yaml`` reads
every Snakemake ``benchmark:`` TSV under ``benchmarks/`` (of a finished study) and
writes a profile for ``snakemake-executor-plugin-slurm``. Per rule, over all its jobs
(datasets, methods):

* ``threads``: the CPU time over the wall time of the busiest job, rounded (what the
  job really used); written only where that is more than 1, otherwise the rule's own
  ``threads`` stay (a benchmark on a loaded machine under-counts parallel CPU use);
* ``mem_mb``: the largest resident set size times ``mem_margin`` (default 1.5),
  rounded up to 256 MB, at least ``min_mem_mb``;
* ``runtime`` (minutes): the longest wall time times ``time_scale`` (default 3: a
  slower node, a larger study) , rounded up, at least ``min_runtime``.

Rules without a benchmark file (the quick plotting and table jobs) get the profile's
``default-resources``. Measure on a study like the one you will run (a smaller one on
the cluster's own nodes first, then ``--time-scale`` for the size ratio).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import pandas as pd
import yaml

from wheelgp.tables.benchmarks import read_benchmarks

#: Rules defined once per dataset; their benchmark folder holds one file per dataset.
PER_DATASET_RULES = {"simulate": "simulate_{wildcards}"}

DEFAULT_RESOURCES = {"mem_mb": 2048, "runtime": 15}

HEADER = """\
# SLURM workflow profile for snakemake-executor-plugin-slurm (see docs/usage.md, "On a cluster").
# Generated from measured benchmarks by
#   python -m wheelgp.cluster {source} {options}
# Do not edit the numbers by hand: rerun the command on your own benchmarks/.
# Account and partition are site-specific: regenerate with --account/--partition (a
# --default-resources on the command line would replace the defaults below, not add to them).
"""


def rule_name(rule: str, wildcards: str) -> str:
    pattern = PER_DATASET_RULES.get(rule)
    return pattern.format(wildcards=wildcards) if pattern else rule


def rule_resources(
    bench: pd.DataFrame,
    mem_margin: float = 1.5,
    time_scale: float = 3.0,
    min_mem_mb: int = 1024,
    min_runtime: int = 5,
) -> pd.DataFrame:
    """Per rule: ``threads, mem_mb, runtime`` (minutes) from ``read_benchmarks`` rows."""
    if bench.empty:
        return pd.DataFrame(columns=["rule", "threads", "mem_mb", "runtime"])
    frame = bench.assign(
        rule=[rule_name(r, w) for r, w in zip(bench["rule"], bench["wildcards"], strict=True)]
    )
    rows = []
    for rule, jobs in frame.groupby("rule", sort=True):
        wall = jobs["wall_seconds"].clip(lower=1e-3)
        used = (jobs["cpu_seconds"] / wall).max()
        threads = max(1, math.ceil(used - 0.2)) if pd.notna(used) else 1
        rss = jobs["max_rss_mib"].max()
        mem = 0 if pd.isna(rss) else rss * 1.048576 * mem_margin  # MiB -> MB
        rows.append(
            {
                "rule": rule,
                "threads": int(threads),
                "mem_mb": int(max(min_mem_mb, 256 * math.ceil(mem / 256))),
                "runtime": int(max(min_runtime, math.ceil(wall.max() * time_scale / 60))),
            }
        )
    return pd.DataFrame(rows)


def slurm_profile(
    resources: pd.DataFrame,
    jobs: int = 100,
    account: str | None = None,
    partition: str | None = None,
) -> dict:
    """The profile as a dict: executor, default resources, per-rule threads and resources."""
    defaults = dict(DEFAULT_RESOURCES)
    if account:
        defaults["slurm_account"] = account
    if partition:
        defaults["slurm_partition"] = partition
    profile = {"executor": "slurm", "jobs": jobs, "latency-wait": 60}
    profile["default-resources"] = defaults
    threads = {r.rule: int(r.threads) for r in resources.itertuples() if r.threads > 1}
    if threads:
        profile["set-threads"] = threads
    profile["set-resources"] = {
        r.rule: {"mem_mb": int(r.mem_mb), "runtime": int(r.runtime)} for r in resources.itertuples()
    }
    return profile


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m wheelgp.cluster", description=__doc__)
    parser.add_argument("benchmarks", help="the benchmarks/ folder of a finished study")
    parser.add_argument("--mem-margin", type=float, default=1.5)
    parser.add_argument("--time-scale", type=float, default=3.0)
    parser.add_argument("--jobs", type=int, default=100, help="jobs queued at once")
    parser.add_argument("--account", help="slurm_account of every job")
    parser.add_argument("--partition", help="slurm_partition of every job")
    args = parser.parse_args(argv)
    root = Path(args.benchmarks)
    paths = sorted(root.rglob("*.tsv"))
    if not paths:
        parser.error(f"no benchmark files under {root}")
    resources = rule_resources(read_benchmarks(paths, root.name), args.mem_margin, args.time_scale)
    options = f"--mem-margin {args.mem_margin:g} --time-scale {args.time_scale:g}"
    for name in ("account", "partition"):
        if getattr(args, name):
            options += f" --{name} {getattr(args, name)}"
    sys.stdout.write(HEADER.format(source=args.benchmarks, options=options))
    sys.stdout.write(f"# from {len(paths)} benchmark files\n")
    profile = slurm_profile(resources, args.jobs, args.account, args.partition)
    sys.stdout.write(yaml.safe_dump(profile, sort_keys=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
