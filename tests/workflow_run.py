"""Running Snakemake on a temporary copy of the repository: the tests' and
``tests/three_studies.py``'s shared helpers."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import yaml
from conftest import REPO

SNAKEMAKE = [sys.executable, "-m", "snakemake"]
COPIED = ("Snakefile", "workflow", "config", "profiles")
# Columns that hold wall-clock measurements; everything else must be reproducible.
TIMING = re.compile(r"(?i)(seconds|time)")


def copy_repo(dest: Path) -> Path:
    dest.mkdir(parents=True, exist_ok=True)
    for name in COPIED:
        source = REPO / name
        if source.is_dir():
            shutil.copytree(source, dest / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(source, dest / name)
    return dest


def snakemake(workdir: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    result = subprocess.run(
        [*SNAKEMAKE, "--cores", "2", *args],
        cwd=workdir,
        capture_output=True,
        text=True,
    )
    if check and result.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed:\n{result.stderr[-6000:]}")
    return result


def planned_jobs(workdir: Path, *args: str) -> list[str]:
    """Output files that a run would (re)create, from `snakemake --summary`."""
    out = snakemake(workdir, "--summary", *args).stdout
    rows = [line.split("\t") for line in out.splitlines()[1:] if "\t" in line]
    return sorted(row[0] for row in rows if row[-1].strip() != "no update")


def parquet_contents(root: Path) -> dict[str, pd.DataFrame]:
    frames = {}
    for path in sorted((root / "results").rglob("*.parquet")):
        if "benchmark" in path.name:
            continue
        frame = pd.read_parquet(path)
        frames[str(path.relative_to(root))] = frame[
            [c for c in frame.columns if not TIMING.search(c)]
        ]
    return frames


SMOKE_STUDY = ("--configfile", "config/smoke.yaml")


def write_table_study(workdir: Path) -> None:
    """config/tab.yaml: one table dataset (60 rows, 10 groups) with the smoke study's budgets."""
    rng = np.random.default_rng(3)
    table = pd.DataFrame(rng.normal(size=(60, 3)), columns=["a", "b", "c"])
    table["y"] = np.sin(table["a"]) + 0.5 * table["b"] + 0.1 * rng.normal(size=60)
    table["batch"] = np.arange(60) // 6
    (workdir / "data" / "raw").mkdir(parents=True, exist_ok=True)
    table.to_csv(workdir / "data" / "raw" / "tab.csv", index=False)
    study = yaml.safe_load((workdir / "config" / "smoke.yaml").read_text())
    study.update(
        study="tab",
        datasets={"tab": {"table": {"path": "data/raw/tab.csv", "target": "y", "group": "batch"}}},
    )
    study["multifidelity"]["pairs"] = []
    (workdir / "config" / "tab.yaml").write_text(yaml.safe_dump(study, sort_keys=False))
